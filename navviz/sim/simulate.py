"""``simulate(config, out_folder)``: one simulated drive written as a session.

Three passes: (1) the drivers run (poses and moving objects per frame, no rendering);
(2) GPS, map and the drawn route are made from that drive; (3) every frame is rendered
(camera + laser from one ray caster) and streamed to the ``SessionWriter`` with its truth.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from navviz.atomic import staged_folder
from navviz.errors import SessionError
from navviz.geometry import T_world_vehicle
from navviz.session import LaserScan, Provenance, SessionWriter, atomic_write_bytes
from navviz.session import layout as L
from navviz.sim.agents import Crosser, Pedestrian, moving_boxes, spawn_crossers, spawn_pedestrians, spawn_vehicles
from navviz.sim.appearance import make_appearance
from navviz.sim.boxes import Boxes
from navviz.sim.config import SimConfig
from navviz.sim.driver import Traffic, Vehicle
from navviz.sim.gps import enu_to_lat_lon, simulate_gps
from navviz.sim.mapdraw import RouteDrawing, draw_map, draw_route
from navviz.sim.objects import CAR_RGB
from navviz.sim.paths import LanePath, lane_path
from navviz.sim.planner import route_spec
from navviz.sim.render import cast_laser, render_camera
from navviz.sim.sensors import calibration, make_camera, make_laser
from navviz.sim.world import World, build_world

SUBSTEPS = 1
MAX_FRAMES = 50_000
STALL_FRAMES = 600


@dataclass(frozen=True)
class Drive:
    """The result of pass 1: ``stamp_s (N,)``, ego ``poses_xyz_yaw (N, 4)``, ego rear-axle
    arc length ``s_m (N,)`` along ``path``, the moving boxes of each frame, and the ego's
    footprint (length, width, centre ahead of the rear axle) for collision checks."""

    stamp_s: np.ndarray
    poses_xyz_yaw: np.ndarray
    s_m: np.ndarray
    path: LanePath
    moving: list[Boxes]
    ego_size: tuple[float, float, float]


def drive(world: World, config: SimConfig, progress: bool = False) -> Drive:
    """Run the ego driver and the traffic over the config's route (no sensors yet)."""
    spec = route_spec(world.graph, config.route, config.world_seed, config.decisions)
    path = lane_path(world.graph, spec.nodes)
    rng = np.random.default_rng([config.world_seed, config.drive_seed, 3])
    ego = Vehicle(0, path, spec.start_m, config.cruise_mps)
    vehicles = spawn_vehicles(world.graph, ego, rng, config.cars, config.cyclists)
    peds: list[Pedestrian | Crosser] = [*spawn_pedestrians(world.graph, rng, config.pedestrians, len(vehicles))]
    peds += spawn_crossers(world.graph, rng, config.crossers, len(vehicles) + len(peds))
    junction_xy = np.array([world.graph.nodes[n] for n in world.graph.nodes if world.graph.degree(n) >= 3])
    traffic = Traffic(vehicles, junction_xy, peds, np.random.default_rng([config.drive_seed, 5]),
                      config.wander_sigma_m, config.wander_length_m, config.wander_max_m)
    first_inst = int(world.static.instance.max(initial=0)) + 1
    colours = np.random.default_rng([config.drive_seed, 9]).uniform(0.1, 0.9, (64, 3)).astype(np.float32)
    cap = config.frames or spec.default_frames or MAX_FRAMES
    end_s = path.length_m - spec.end_margin_m
    dt = 1.0 / config.rate_hz
    stamps, poses, s_list, moving = [], [], [], []
    bar = tqdm(total=cap if cap < MAX_FRAMES else None, desc="driving", unit="frame", disable=not progress, leave=False)
    for i in range(min(cap, MAX_FRAMES)):
        xy, yaw = ego.pose()
        stamps.append(1.7e9 + i * dt)
        poses.append((xy[0], xy[1], 0.0, yaw))
        s_list.append(ego.s_m)
        moving.append(moving_boxes(traffic.vehicles, traffic.pedestrians, first_inst, colours))
        if ego.s_m >= end_s or (i > STALL_FRAMES and s_list[-1] - s_list[-STALL_FRAMES] < 0.01):
            break  # arrived, or stuck for a minute (ends the drive rather than idling forever)
        for _ in range(SUBSTEPS):
            traffic.step(dt / SUBSTEPS)
        bar.update()
    bar.close()
    return Drive(np.array(stamps), np.array(poses), np.array(s_list), path, moving,
                 (ego.length_m, ego.width_m, ego.centre_ahead_m))


def junction_truth(path: LanePath, s_m: np.ndarray) -> list[dict]:
    """Junctions the drive reaches: the frame ~12 m before each, its position, options and way taken."""
    out = []
    for j in path.junctions:
        hit = np.flatnonzero(s_m >= j.s_m - 12.0)
        if len(hit) and s_m[-1] >= j.s_m:
            out.append({"frame": int(hit[0]), "xy_m": list(j.xy_m), "options": list(j.options), "taken": j.taken,
                        "s_m": j.s_m})
    return out


def simulate(config: SimConfig, out_folder: Path | str, overwrite: bool = False, progress: bool = False) -> Path:
    """Simulate one drive and write it as a session in ``out_folder``; returns the folder."""
    out = Path(out_folder)
    if (out / L.MANIFEST).exists() and not overwrite:
        raise SessionError(out, "a session already exists here (use --overwrite to replace it)")
    if out.exists() and not out.is_dir():
        raise SessionError(out, "exists and is not a folder")
    out.parent.mkdir(parents=True, exist_ok=True)  # fail on an unwritable place before minutes of work
    world = build_world(config.world_seed, config.layout)
    d = drive(world, config, progress)
    look = make_appearance(world, config.drive_seed, config.shadows)
    h, w = config.image_hw
    camera = make_camera((h, w), config.focal_px * w / 648.0, config.camera_forward_m, config.camera_height_m,
                         np.radians(config.camera_pitch_deg))
    laser = make_laser(config.laser_rings, config.laser_azimuth_steps, 0.3, config.laser_height_m,
                       config.laser_max_range_m, config.laser_range_noise_m)
    map_rgb, georef = draw_map(world)
    end = min(float(d.s_m[-1]) + 10.0, d.path.length_m)
    drawing = draw_route(d.path, float(d.s_m[0]), end, georef, config.route_error_m, config.route_spacing_m,
                         np.random.default_rng([config.drive_seed, 13]))
    gps = simulate_gps(d.stamp_s, d.poses_xyz_yaw[:, :2], config.gps_rate_hz, config.gps_bias_sigma_m,
                       config.gps_bias_tau_s, config.gps_noise_sigma_m, np.random.default_rng([config.drive_seed, 17]))
    route_s = drawing.drawn_s_of(d.s_m)
    noise = np.random.default_rng([config.drive_seed, 19])
    # written beside ``out`` and swapped in when complete: a kill keeps the old session (navviz.atomic)
    with staged_folder(out) as tmp, SessionWriter(tmp, jpeg_quality=config.jpeg_quality) as wr:
        for i in tqdm(range(len(d.stamp_s)), desc="rendering", unit="frame", disable=not progress):
            T = T_world_vehicle(*d.poses_xyz_yaw[i])
            boxes = Boxes.concat([world.static, d.moving[i]])
            cam = render_camera(world, look, boxes, camera, T)
            scan = cast_laser(world, boxes, laser, T, noise)
            wr.add_frame(float(d.stamp_s[i]), cam.rgb, LaserScan(scan.points_vehicle_m, scan.intensity, scan.ring),
                         truth_classes=cam.classes if config.truth_classes else None, truth_route_s_m=float(route_s[i]))
        wr.finish(
            name=out.name, provenance=Provenance("simulator", "navviz.sim", config.to_dict()),
            calibration=calibration(camera, laser), georef=georef,
            rates_hz={"camera": config.rate_hz, "laser": config.rate_hz, "gps": config.gps_rate_hz, "pose": config.rate_hz},
            pose_stamp_s=d.stamp_s, poses_xyz_yaw=d.poses_xyz_yaw, gps_stamp_s=gps.stamp_s,
            gps_lat_lon=enu_to_lat_lon(gps.enu_m, georef.origin_lat_lon), gps_enu_m=gps.enu_m, map_rgb=map_rgb,
            route=drawing.route,
        )
        atomic_write_bytes(tmp / L.TRUTH_JUNCTIONS, json.dumps(junction_truth(d.path, d.s_m), indent=1).encode())
    return out


__all__ = ["CAR_RGB", "Drive", "RouteDrawing", "drive", "junction_truth", "simulate"]
