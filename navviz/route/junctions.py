"""Junctions ahead in an instruction crop, found on the map's road mask.

The plan-view map is web-map style: a few flat colours (roads, sidewalks, grass,
buildings). The palette is the map's most frequent colours; the road entry is the one under
the drawn route (the route runs on roads); a pixel is road when its nearest entry is. In a crop
turned heading-up, a junction ahead is a run of rows where the road reaches much further
sideways from the route's column than it does next to the vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RoadColours:
    """The map's palette ``(P, 3) float32`` (its most frequent colours: web maps are flat
    colours) and which entry is road. A pixel is road when its nearest entry is."""

    palette: np.ndarray
    road_index: int

    @classmethod
    def from_map(cls, map_rgb: np.ndarray, route_px: np.ndarray, size: int = 8) -> RoadColours:
        """Palette = the ``size`` most frequent colours; road = the entry nearest the median
        colour under the route points."""
        h, w = map_rgb.shape[:2]
        step = max(1, int(np.sqrt(h * w / 250_000)))
        px = map_rgb[::step, ::step].reshape(-1, 3).astype(np.int64)
        colours, counts = np.unique((px[:, 0] << 16) | (px[:, 1] << 8) | px[:, 2], return_counts=True)
        top = colours[np.argsort(-counts)[:size]]
        palette = np.stack([(top >> 16) & 255, (top >> 8) & 255, top & 255], 1).astype(np.float32)
        uv = np.round(route_px).astype(np.int64)
        ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        road = np.median(map_rgb[uv[ok, 1], uv[ok, 0]], axis=0) if ok.any() else np.array([255.0, 255, 255])
        return cls(palette, int(np.argmin(np.abs(palette - road).sum(axis=1))))

    def mask(self, rgb: np.ndarray) -> np.ndarray:
        """(H, W) bool road mask of an RGB image."""
        rgb8 = np.ascontiguousarray(rgb[..., :3], dtype=np.uint8)
        packed = (rgb8[..., 0].astype(np.uint32) << 16) | (rgb8[..., 1].astype(np.uint32) << 8) | rgb8[..., 2]
        colours, inverse = np.unique(packed.ravel(), return_inverse=True)  # a map has few distinct colours
        px = np.stack([(colours >> 16) & 255, (colours >> 8) & 255, colours & 255], axis=1).astype(np.float32)
        nearest = np.abs(px[:, None, :] - self.palette[None].astype(np.float32)).sum(axis=2).argmin(axis=1)
        return (nearest == self.road_index)[inverse].reshape(rgb.shape[:2])


@dataclass(frozen=True)
class JunctionAhead:
    """A junction in a heading-up crop: its centre row, the distance ahead (metres) and
    which sides have a road (left / right) beyond the through road."""

    row: float
    distance_m: float
    left: bool
    right: bool


def _side_runs(road: np.ndarray, col: int) -> tuple[np.ndarray, np.ndarray]:
    """(H,) road pixels reached from ``col`` going left and going right, row by row."""
    h, w = road.shape
    col = int(np.clip(col, 0, w - 1))
    left = road[:, col::-1]
    right = road[:, col:]
    run_l = np.where(left.all(axis=1), left.shape[1], np.argmin(left, axis=1))
    run_r = np.where(right.all(axis=1), right.shape[1], np.argmin(right, axis=1))
    return run_l, run_r


def find_junction_ahead(road: np.ndarray, col: float, row_vehicle: float, px_per_m: float,
                        min_ahead_m: float = 2.0, side_m: float = 4.0, edge_gap_m: float = 1.0,
                        min_width_m: float = 3.0) -> JunctionAhead | None:
    """The first junction ahead of ``row_vehicle`` on the road mask of a heading-up crop.

    ``col``: the route's column. A row is part of a junction when the road reaches at least
    ``side_m`` further left or right than next to the vehicle, or reaches the crop's edge
    where next to the vehicle it stops ``edge_gap_m`` short of it (a wide road fills most of
    a small crop); a junction is at least ``min_width_m`` of such rows. A cross road cut by
    the top edge is taken to be as wide as the road the vehicle is on.
    """
    run_l, run_r = _side_runs(road, int(round(col)))
    r0 = int(np.clip(round(row_vehicle), 0, road.shape[0] - 1))
    near = slice(max(r0 - int(2 * px_per_m), 0), r0 + 1)
    if not road[near, int(np.clip(round(col), 0, road.shape[1] - 1))].any():
        return None  # the route column is off the road here: no reference width
    base_l, base_r = np.median(run_l[near]), np.median(run_r[near])
    c = int(np.clip(round(col), 0, road.shape[1] - 1))
    edge_l, edge_r = c + 1, road.shape[1] - c  # run lengths that reach the crop's edges
    extra, gap = side_m * px_per_m, edge_gap_m * px_per_m
    # the road must get wider, not just shift sideways (a bend does that)
    grow = run_l + run_r > base_l + base_r + extra
    wide_l = ((run_l > base_l + extra) & grow) | ((run_l >= edge_l) & (base_l < edge_l - gap) & (run_r >= base_r - gap))
    wide_r = ((run_r > base_r + extra) & grow) | ((run_r >= edge_r) & (base_r < edge_r - gap) & (run_l >= base_l - gap))
    wide = wide_l | wide_r
    rows = np.arange(r0, -1, -1)  # walking ahead = up the image
    k, min_rows = int(min_ahead_m * px_per_m), max(1, int(min_width_m * px_per_m))
    while True:
        while k < len(rows) and not wide[rows[k]]:
            k += 1
        if k >= len(rows):
            return None
        e = k
        while e + 1 < len(rows) and wide[rows[e + 1]]:
            e += 1
        if e - k + 1 >= min_rows or e == len(rows) - 1:
            break
        k = e + 1  # a sliver (a driveway, a ragged edge): keep looking
    block = rows[k:e + 1]
    centre = float(block.mean())
    if e == len(rows) - 1:  # cut by the crop's top edge: assume a cross road as wide as ours
        centre = float(rows[k]) - max(float(base_l + base_r), float(len(block))) / 2.0
    return JunctionAhead(centre, (row_vehicle - centre) / px_per_m, bool(wide_l[block].mean() > 0.5),
                         bool(wide_r[block].mean() > 0.5))


@dataclass(frozen=True)
class GraphJunctions:
    """Junctions of a road graph: ``xy_m (J, 2)`` world metres and, for each, the world
    directions ``arms_rad`` of the roads that leave it (ENU, CCW from x)."""

    xy_m: np.ndarray
    arms_rad: tuple[np.ndarray, ...]


def find_junction_on_graph(junctions: GraphJunctions, out_from_world: np.ndarray, heading_rad: float, col: float,
                           row_vehicle: float, px_per_m: float, min_ahead_m: float = 2.0,
                           lateral_m: float = 6.0, side_deg: float = 30.0) -> JunctionAhead | None:
    """The nearest graph junction ahead of ``row_vehicle`` in a heading-up crop.

    A junction counts when it is in view, at least ``min_ahead_m`` ahead and within
    ``lateral_m`` of the route's column ``col``; it offers left / right when one of its roads
    leaves more than ``side_deg`` to that side of the heading (and not back the way we came).
    """
    if len(junctions.xy_m) == 0:
        return None
    uv = junctions.xy_m @ out_from_world[:, :2].T + out_from_world[:, 2]
    ahead_m = (row_vehicle - uv[:, 1]) / px_per_m
    ok = (uv[:, 1] >= 0) & (ahead_m >= min_ahead_m) & (np.abs(uv[:, 0] - col) <= lateral_m * px_per_m)
    if not ok.any():
        return None
    k = int(np.flatnonzero(ok)[np.argmin(ahead_m[ok])])
    rel = np.angle(np.exp(1j * (junctions.arms_rad[k] - heading_rad)))
    lo, hi = np.radians(side_deg), np.pi - np.radians(side_deg)
    return JunctionAhead(float(uv[k, 1]), float(ahead_m[k]), bool(np.any((rel > lo) & (rel < hi))),
                         bool(np.any((rel < -lo) & (rel > -hi))))


def graph_probes(poses_xyyaw: np.ndarray, junctions: GraphJunctions, before_m: float = 12.0,
                 lateral_m: float = 6.0, side_deg: float = 30.0) -> list[dict]:
    """Compliance probes of a drive without simulator truth, on a road graph's junctions:
    for each junction the drive reaches, the first frame ``before_m`` short of it (within
    ``lateral_m`` of the drive's heading line) and the options its roads offer there
    (straight / left / right), as ``[{frame, xy_m, options}]`` like ``truth/junctions.json``."""
    xy, yaw = np.asarray(poses_xyyaw[:, :2], np.float64), np.asarray(poses_xyyaw[:, 2], np.float64)
    u = np.stack([np.cos(yaw), np.sin(yaw)], 1)
    out = []
    for k, j in enumerate(junctions.xy_m):
        d = j - xy
        ahead = (d * u).sum(1)
        side = np.abs(d[:, 0] * u[:, 1] - d[:, 1] * u[:, 0])
        near = np.flatnonzero((ahead <= before_m) & (ahead > 0) & (side <= lateral_m))
        if not len(near) or not np.any((ahead[near[0]:] <= 1.0) & (side[near[0]:] <= lateral_m)):
            continue  # never this close, or never reached
        f = int(near[0])
        rel = np.degrees(np.angle(np.exp(1j * (junctions.arms_rad[k] - yaw[f]))))
        options = [name for name, hit in (("straight", np.abs(rel) < side_deg),
                                          ("left", (rel > side_deg) & (rel < 180 - side_deg)),
                                          ("right", (rel < -side_deg) & (rel > side_deg - 180))) if hit.any()]
        if len(options) >= 2:
            out.append({"frame": f, "xy_m": j.tolist(), "options": options})
    return out
