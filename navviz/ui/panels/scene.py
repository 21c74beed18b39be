"""The 3D scene in the vehicle frame: the map as a ground plane with the cost map painted on
it (or, with "Cost map relief", the cost map as a coloured height field: one square point per
cell), the laser points, the vehicle, the human's future trajectory, the planned path and the
route nearby: shift+click on the ground selects a frame or chooses a route point.

The painted cost map is the default because of what a browser without a GPU pays for each
frame it renders (software WebGL, 1600 x 1000 tab, docs/web-tool.md): the height field's
22,500 square points cost about 35 ms of a frame's 85, the cost map on the ground texture
nothing beyond the ground itself; the default lights cast no shadows (the car's box was the
only thing casting one).

Nodes are added once and then updated through their handles, and only when what they
show changed (``Shown``): the laser points, the ground map and the human's future follow
the frame, the cost map and the planned path the frame and the probe. The laser scan is
thinned to one return per 15 cm cube (``thin_laser``), at most ``LASER_MAX`` of them, and
drawn with slightly larger points.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import cv2
import numpy as np

from navviz.costmap import CostMap, GridConfig
from navviz.ui import render, seams
from navviz.ui.mapview import MapCanvas
from navviz.ui.panels.common import Shown, from_user
from navviz.ui.pipeline import FrameResult
from navviz.ui.state import AppState

GROUND_EXTENT_M = 80.0
GROUND_PX = (256, 512)  # texture side: the map's own resolution within these (simulated maps: 0.5 m/px -> 256),
# or the cost map's cells when it is painted on the ground (0.2 m cells -> 400)
GROUND_Z = -0.05
EMPTY3 = np.zeros((1, 3), np.float32)
LASER_VOXEL_M = 0.15  # the 3D view keeps one laser return per cube of this side
LASER_POINT_M = 0.08
FUTURE_RGB, PLANNED_RGB, ROUTE_RGB = (40, 200, 40), (255, 140, 0), (220, 40, 40)


def thin_laser(points_vehicle_m: np.ndarray, voxel_m: float = LASER_VOXEL_M) -> np.ndarray:
    """Indices (ascending) of one return per ``voxel_m`` cube: the dense rings near the car
    thin out, the sparse far returns all stay (a 20,000-return scan of the demo drive keeps
    ~14,000). Fewer points to send each frame and for the browser to draw, in software
    WebGL on GPU-less machines, on every animation frame."""
    if len(points_vehicle_m) == 0:
        return np.zeros(0, np.intp)
    q = np.floor(points_vehicle_m / voxel_m).astype(np.int64) & 0x1FFFFF  # 21 bits an axis (+-157 km)
    key = (q[:, 0] << 42) | (q[:, 1] << 21) | q[:, 2]
    _, first = np.unique(key, return_index=True)
    return np.sort(first)


@dataclass
class Handles:
    laser: Any
    ground: Any
    future: Any
    planned: Any
    route: Any
    vehicle: Any
    costmap: Any | None = None
    cells_xy: tuple[GridConfig, np.ndarray] | None = None  # (grid, (n, 2) float32 cell centres) of the cost-map grid, made once per grid
    last_push_s: float = 0.0  # monotonic time of the last 3D update (playback throttle)


MAX_SEGMENTS = 160  # every polyline is sent as this many segments (its colours fixed at creation)


HEIGHT_M_PER_COST = 0.15  # the cost map's height field: z = min(cost, 8) * this
LINE_LIFT_M = 0.12  # the lines ride this high above the cost map's surface under them


def surface_z(xy: np.ndarray | None, cm: CostMap | None, lift_m: float = LINE_LIFT_M) -> np.ndarray | float:
    """(m,) heights for a (m, 2) polyline: over the cost map, the highest cell of the 3 x 3
    around each point plus ``lift_m``, so the line is never hidden inside the height field
    (it lay at z ~ 0, under every costly cell); off the grid, ``lift_m``."""
    if xy is None or len(xy) == 0 or cm is None:
        return lift_m
    height = np.minimum(np.asarray(cm.cost, np.float64), 8.0) * HEIGHT_M_PER_COST
    X, Y = height.shape
    ij, inside = cm.grid.cell_of(np.asarray(xy, np.float64))
    best = np.zeros(len(ij))
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            best = np.maximum(best, height[np.clip(ij[:, 0] + dx, 0, X - 1), np.clip(ij[:, 1] + dy, 0, Y - 1)])
    return np.where(inside, best, 0.0) + lift_m


def _segments(xy: np.ndarray | None, z: float | np.ndarray, n: int = MAX_SEGMENTS) -> np.ndarray:
    """(n, 2, 3) float32 line segments of a (m, 2) polyline at height ``z``: always ``n``
    of them (a long line is thinned, a short one ends in zero-length segments), so a
    line's per-point colours, sent once when the node is made, always match its points.
    (Colours set after creation could be lost on a page's first load: the lines drew
    white-grey.)"""
    if xy is None or len(xy) < 2:
        return np.zeros((n, 2, 3), np.float32)
    xy = np.asarray(xy, np.float64)
    zz = np.broadcast_to(np.asarray(z, np.float64), (len(xy),))
    if len(xy) > n + 1:
        keep = np.round(np.linspace(0, len(xy) - 1, n + 1)).astype(np.intp)
        xy, zz = xy[keep], zz[keep]
    p = np.c_[xy, zz].astype(np.float32)
    seg = np.repeat(p[-1:][None], n, axis=0).reshape(n, 1, 3).repeat(2, axis=1)
    seg[: len(p) - 1, 0], seg[: len(p) - 1, 1] = p[:-1], p[1:]
    return seg


def _line(sc: Any, name: str, rgb: tuple[int, int, int], thickness: float) -> Any:
    """A polyline node of ``MAX_SEGMENTS`` segments in one colour (only its points change later)."""
    seg = _segments(None, 0.0)
    return sc.add_line_segments(name, seg, np.broadcast_to(np.array(rgb, np.uint8), seg.shape).copy(),
                                thickness=thickness)


CHASE_POSITION_M, CHASE_LOOK_AT_M = (-14.0, 0.0, 11.0), (10.0, 0.0, 0.0)  # behind and above the car


def chase_view(client: Any) -> None:
    """Put the tab's 3D camera behind and above the vehicle, looking ahead (navviz's view;
    viser's own "Reset View" knows nothing of it)."""
    client.camera.up_direction = (0.0, 0.0, 1.0)
    client.camera.position = CHASE_POSITION_M
    client.camera.look_at = CHASE_LOOK_AT_M


def build(client: Any, state: AppState, on_ground_click: Callable[[float, float, bool], None]) -> Handles:
    """Add the nodes; a click on the ground map calls ``on_ground_click(x, y, shift)`` (vehicle m)."""
    with client.gui.add_folder("3D view", order=5, expand_by_default=False):
        reset = client.gui.add_button("Reset 3D view (chase)", hint="R: behind and above the car, looking ahead")
        relief = client.gui.add_checkbox(
            "Cost map relief", initial_value=state.toggles.relief,
            hint="The 3D cost map as a height field (height = cost) instead of painted on the ground. Slower "
                 "in a browser without a GPU: about 35 ms more per rendered frame in software WebGL.")
    reset.on_click(lambda _: chase_view(client))
    relief.on_update(from_user(lambda _: state.set_toggles(relief=bool(relief.value))))
    client.gui.add_command("3D view: reset to the chase view", hotkey="R").on_trigger(lambda _: chase_view(client))
    sc = client.scene
    sc.set_up_direction("+z")
    sc.configure_default_lights(enabled=True, cast_shadow=False)
    ground = sc.add_image("/ground_map", np.full((8, 8, 3), 240, np.uint8), GROUND_EXTENT_M, GROUND_EXTENT_M,
                          position=(0.0, 0.0, GROUND_Z), receive_shadow=False, cast_shadow=False)
    laser = sc.add_point_cloud("/laser", EMPTY3, (200, 200, 200), point_size=LASER_POINT_M)
    future = _line(sc, "/future", FUTURE_RGB, 0.25)
    planned = _line(sc, "/planned", PLANNED_RGB, 0.25)
    route = _line(sc, "/route", ROUTE_RGB, 0.2)
    vehicle = sc.add_box("/vehicle", color=(60, 60, 70), dimensions=(4.5, 1.8, 1.5), position=(1.4, 0.0, 0.75))
    h = Handles(laser, ground, future, planned, route, vehicle)

    def clicked(event: Any, shift: bool) -> None:
        o, d = np.asarray(event.ray_origin), np.asarray(event.ray_direction)
        if abs(d[2]) < 1e-9:
            return
        t = (GROUND_Z - o[2]) / d[2]
        on_ground_click(float(o[0] + t * d[0]), float(o[1] + t * d[1]), shift)

    # a plain click belongs to orbiting the view (it acts only where the user opted into click
    # editing, the route editor); a shift+click selects a frame or chooses a route point
    ground.on_click(lambda event: clicked(event, False))
    ground.on_click(modifier="shift")(lambda event: clicked(event, True))

    return h


PLAYBACK_3D_PERIOD_S = 0.2  # during playback the 3D scene follows at most 5 times a second
LASER_MAX = 6000  # the 3D view draws at most this many laser returns (thinned evenly)


def update(client: Any, h: Handles, state: AppState, res: FrameResult, canvas: MapCanvas, shown: Shown) -> None:
    """Push what changed; during playback at most every ``PLAYBACK_3D_PERIOD_S`` (the browser
    rebuilds the scene in software WebGL: skipping to the newest frame keeps it from falling
    behind, while the camera view follows every frame)."""
    now = time.monotonic()
    if state.playing and now - h.last_push_s < PLAYBACK_3D_PERIOD_S:
        return
    h.last_push_s = now
    _update(client, h, state, res, canvas, shown)


def _update(client: Any, h: Handles, state: AppState, res: FrameResult, canvas: MapCanvas, shown: Shown) -> None:
    ctx = state.ctx
    assert ctx is not None  # drawn and edited only while a session is open
    pose = ctx.pose_xyzyaw[res.frame]
    frame_key = (ctx.serial, res.frame)
    result_key = (ctx.serial, ctx.version, res.frame, replace(state.probe, compare=False))
    relief = state.toggles.relief
    painted = None if relief else res.cost_map
    if shown.changed("ground", (frame_key, None if relief else result_key)):
        mpp = canvas.mpp if painted is None else float(painted.grid.cell_m)
        side = int(np.clip(round(GROUND_EXTENT_M / mpp), *GROUND_PX))
        ground = canvas.ground_texture(pose[[0, 1, 3]], GROUND_EXTENT_M, side)
        if not relief:  # the cost map and the lines painted on the ground (one textured plane)
            if painted is not None:
                ground = paint_cost_map(ground, painted, GROUND_EXTENT_M)
            ground = paint_lines(ground, [(res.route_vehicle_xy_m, ROUTE_RGB, 0.3),
                                          (res.future_vehicle_xy_m, FUTURE_RGB, 0.4),
                                          (res.planned_vehicle_xy_m, PLANNED_RGB, 0.4)], GROUND_EXTENT_M)
        h.ground.image = ground
    pts = res.scan.points_vehicle_m
    if len(pts) and shown.changed("laser", (frame_key, state.toggles.laser_colour)):
        keep = thin_laser(pts)
        if len(keep) > LASER_MAX:
            keep = keep[:: -(-len(keep) // LASER_MAX)]
        pts = pts[keep]
        cols = (render.intensity_colours(res.scan.intensity[keep]) if state.toggles.laser_colour == "intensity"
                else render.height_colours(pts))
        h.laser.points, h.laser.colors = pts.astype(np.float32), cols
    if shown.changed("relief", relief):
        for line in (h.future, h.planned, h.route):
            line.visible = relief
        if not relief:
            if h.costmap is not None:
                h.costmap.remove()
                h.costmap, h.cells_xy = None, None
            for name in ("future", "route", "planned", "costmap"):
                shown.forget(name)  # (drawn again when relief is turned back on)
    if not relief:
        return
    # the lines lie on the cost map's surface (so they follow the probe too)
    if shown.changed("future", result_key):
        h.future.points = _segments(res.future_vehicle_xy_m, surface_z(res.future_vehicle_xy_m, res.cost_map, 0.1))
    if shown.changed("route", result_key):
        h.route.points = _segments(res.route_vehicle_xy_m, surface_z(res.route_vehicle_xy_m, res.cost_map, 0.06))
    if shown.changed("planned", result_key):
        h.planned.points = _segments(res.planned_vehicle_xy_m, surface_z(res.planned_vehicle_xy_m, res.cost_map, 0.14))
    if shown.changed("costmap", result_key):
        _update_costmap(client, h, res)


def paint_lines(ground: np.ndarray, lines: list[tuple[np.ndarray | None, tuple[int, int, int], float]],
                extent_m: float) -> np.ndarray:
    """The ground texture with polylines ``(xy: (m, 2) vehicle metres or None, rgb, width m)``
    painted on it, in order (anti-aliased, at least 2 px wide)."""
    side = ground.shape[0]
    mpp = extent_m / side
    for xy, rgb, width_m in lines:
        if xy is None or len(xy) < 2:
            continue
        px = np.round((np.asarray(xy, np.float64) + extent_m / 2) / mpp * 16).astype(np.int32)  # (col, row), 4 bits
        cv2.polylines(ground, [px.reshape(-1, 1, 2)], False, tuple(int(v) for v in rgb),
                      max(2, int(round(width_m / mpp))), cv2.LINE_AA, shift=4)
    return ground


def paint_cost_map(ground: np.ndarray, cm: CostMap, extent_m: float) -> np.ndarray:
    """The ground texture (``MapCanvas.ground_texture``: column -> +x, row down -> +y, centred
    on the vehicle, ``extent_m`` a side) with the cost map's cell colours painted over its grid
    (nearest cell per pixel; the part of the grid outside the texture is left out)."""
    out = ground.copy()
    side = out.shape[0]
    mpp = extent_m / side
    g = cm.grid
    c0, c1 = (np.array([g.x_min_m, g.x_max_m]) + extent_m / 2) / mpp
    r0, r1 = (np.array([g.y_min_m, g.y_max_m]) + extent_m / 2) / mpp
    c0, c1, r0, r1 = (int(round(v)) for v in (c0, c1, r0, r1))
    if c1 <= c0 or r1 <= r0:
        return out
    from navviz.costmap.export import cell_colours

    cells = np.ascontiguousarray(cell_colours(cm).transpose(1, 0, 2))  # rows: y (left) up, columns: x forward
    cells = cv2.resize(cells, (c1 - c0, r1 - r0), interpolation=cv2.INTER_NEAREST)
    cc0, cc1, rr0, rr1 = max(c0, 0), min(c1, side), max(r0, 0), min(r1, side)
    if cc1 > cc0 and rr1 > rr0:
        out[rr0:rr1, cc0:cc1] = cells[rr0 - r0:rr1 - r0, cc0 - c0:cc1 - c0]
    return out


def _update_costmap(client: Any, h: Handles, res: FrameResult) -> None:
    """The cost map as a coloured height field: one square point per cell, updated in place
    (the cell centres are made once per grid; only the heights and colours change)."""
    cm = res.cost_map
    if cm is None:
        return
    if h.cells_xy is None or h.cells_xy[0] != cm.grid:
        x, y = cm.grid.centres()
        xx, yy = np.meshgrid(np.asarray(x, np.float32), np.asarray(y, np.float32), indexing="ij")
        h.cells_xy = (cm.grid, np.stack([xx.ravel(), yy.ravel()], 1))
    cells = h.cells_xy
    assert cells is not None
    got = seams.cost_map_cells(cm, HEIGHT_M_PER_COST, xy=cells[1])
    if got is None:  # (only without a cost map, ruled out above)
        return
    pts, cols = got
    if h.costmap is None:
        cell = float(cm.grid.cell_m)
        h.costmap = client.scene.add_point_cloud("/costmap", pts, cols, point_size=cell * 1.05, point_shape="square",
                                                 point_shading="flat")
    else:
        h.costmap.points, h.costmap.colors = pts, cols


def clear(h: Handles, shown: Shown) -> None:
    """No session open (or a broken one): the 3D scene empty, not the previous drive's."""
    h.ground.image = np.full((8, 8, 3), 240, np.uint8)
    h.laser.points, h.laser.colors = EMPTY3, np.full((1, 3), 200, np.uint8)
    for line in (h.future, h.planned, h.route):
        line.points = _segments(None, 0.0)
    if h.costmap is not None:
        h.costmap.remove()
        h.costmap, h.cells_xy = None, None
    for name in ("ground", "laser", "future", "route", "planned", "costmap", "relief"):
        shown.forget(name)
