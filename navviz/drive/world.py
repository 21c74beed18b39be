"""The simulated world of a closed-loop run: the campus, its traffic, and an ego that the
loop moves (not its lane path), rendered by the simulator's own camera and laser.

``ExternalEgo`` is the simulator's ``Vehicle`` whose pose is set from outside, so the
traffic (``navviz.sim.driver.Traffic``) brakes for it, pedestrians wait for it and the
junction rule holds for it as in a logged drive; after each traffic step the loop puts back
the ego's true progress along its lane path (``place``), which the junction rule reads.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navviz.drive.config import DriveConfig
from navviz.geometry import T_world_vehicle
from navviz.labels.geometric import nearest_on_polyline
from navviz.session import Calibration, Georef, LaserScan
from navviz.sim.agents import Crosser, Pedestrian, moving_boxes, spawn_crossers, spawn_pedestrians, spawn_vehicles
from navviz.sim.appearance import Appearance, make_appearance
from navviz.sim.boxes import Boxes
from navviz.sim.driver import Traffic, Vehicle
from navviz.sim.mapdraw import RouteDrawing, draw_map, draw_route
from navviz.sim.paths import LanePath
from navviz.sim.render import cast_laser, render_camera
from navviz.sim.sensors import CameraModel, LaserModel, calibration, make_camera, make_laser
from navviz.sim.world import World, build_world


@dataclass
class ExternalEgo(Vehicle):
    """The ego of the closed loop: ``pose()`` is where the controller put it."""

    xy_m: np.ndarray = field(default_factory=lambda: np.zeros(2))
    yaw_rad: float = 0.0

    def pose(self) -> tuple[np.ndarray, float]:
        return self.xy_m.copy(), float(self.yaw_rad)


@dataclass(frozen=True)
class Sensed:
    """What the vehicle's sensors give at one step: ``image (H, W, 3) uint8`` RGB, the laser
    scan (vehicle frame) and the truth class image ``classes (H, W) uint8``."""

    image: np.ndarray
    scan: LaserScan
    classes: np.ndarray


class SimWorld:
    """One campus with traffic and an externally driven ego on ``path`` (a lane path)."""

    def __init__(self, config: DriveConfig, path: LanePath, world: World | None = None) -> None:
        c = config
        self.config, self.path = c, path
        self.world: World = world if world is not None else build_world(c.world_seed)
        rng = np.random.default_rng([c.world_seed, c.seed, 3])
        start_xy, start_yaw = path.at(c.start_m)
        self.ego = ExternalEgo(0, path, c.start_m, c.cruise_mps, xy_m=np.asarray(start_xy, float),
                               yaw_rad=float(start_yaw))
        vehicles = spawn_vehicles(self.world.graph, self.ego, rng, c.cars, c.cyclists)
        peds: list[Pedestrian | Crosser] = [*spawn_pedestrians(self.world.graph, rng, c.pedestrians, len(vehicles))]
        peds += spawn_crossers(self.world.graph, rng, c.crossers, len(vehicles) + len(peds))
        graph = self.world.graph
        junction_xy = np.array([graph.nodes[n] for n in graph.nodes if graph.degree(n) >= 3])
        self.traffic = Traffic(vehicles, junction_xy, peds, np.random.default_rng([c.seed, 5]), 0.0, 30.0, 0.0)
        self.first_instance = int(self.world.static.instance.max(initial=0)) + 1
        self.colours = np.random.default_rng([c.seed, 9]).uniform(0.1, 0.9, (64, 3)).astype(np.float32)
        self.look: Appearance = make_appearance(self.world, c.seed, True)
        h, w = c.image_hw
        self.camera: CameraModel = make_camera((h, w), 330.0 * w / 648.0, 1.2, 1.45, np.radians(5.0))
        self.laser: LaserModel = make_laser(16, c.laser_azimuth_steps, 0.3, 1.9, 100.0, 0.02)
        self.calibration: Calibration = calibration(self.camera, self.laser)
        self.georef: Georef
        self.map_rgb, self.georef = draw_map(self.world)
        self.drawing: RouteDrawing = draw_route(path, c.start_m, path.length_m, self.georef, c.route_error_m,
                                                (5.0, 15.0), np.random.default_rng([c.seed, 13]))
        self.noise = np.random.default_rng([c.seed, 19])

    @property
    def end_s_m(self) -> float:
        """Where the route counts as completed (arc length on the lane path)."""
        return self.path.length_m - self.config.end_margin_m

    def moving(self) -> Boxes:
        """Boxes of every vehicle but the ego, and every pedestrian, now."""
        return moving_boxes(self.traffic.vehicles, self.traffic.pedestrians, self.first_instance, self.colours)

    def sense(self, xy_m: np.ndarray, yaw_rad: float) -> Sensed:
        """Render camera and laser at the ego pose ``xy_m (2,)``, ``yaw_rad``."""
        T = T_world_vehicle(float(xy_m[0]), float(xy_m[1]), 0.0, float(yaw_rad))
        boxes = Boxes.concat([self.world.static, self.moving()])
        cam = render_camera(self.world, self.look, boxes, self.camera, T)
        scan = cast_laser(self.world, boxes, self.laser, T, self.noise)
        return Sensed(cam.rgb, LaserScan(scan.points_vehicle_m, scan.intensity, scan.ring), cam.classes)

    def progress_s_m(self, xy_m: np.ndarray, near_s_m: float, window_m: float = 30.0) -> tuple[float, float]:
        """(arc length, signed lateral offset left of the lane path) of ``xy_m`` near ``near_s_m``."""
        k, s = nearest_on_polyline(self.path.xy_m, np.asarray(xy_m, float), near_s_m - window_m, near_s_m + window_m)
        p, h = self.path.at(s)
        d = np.asarray(xy_m, float) - p
        return s, float(-np.sin(h) * d[0] + np.cos(h) * d[1])

    def place(self, xy_m: np.ndarray, yaw_rad: float, v_mps: float, s_m: float) -> None:
        """Put the ego where the loop moved it (pose, speed, true progress on its lane path)."""
        self.ego.xy_m, self.ego.yaw_rad = np.asarray(xy_m, float), float(yaw_rad)
        self.ego.v_mps, self.ego.s_m = float(v_mps), float(s_m)

    def step(self, dt_s: float) -> None:
        """Advance traffic and pedestrians by ``dt_s`` (the ego's own step is undone by ``place``)."""
        e = self.ego
        keep = (e.xy_m.copy(), e.yaw_rad, e.v_mps, e.s_m)
        self.traffic.step(dt_s)
        self.place(*keep)
