"""Junctions ahead in an instruction crop, found on the map's road mask.

The plan-view map is web-map style: roads in one light colour on a different background.
The road colour is read under the drawn route (the route runs on roads), the background
colour from the whole map; a pixel is road when it is nearer the road colour. In a crop
turned heading-up, a junction ahead is a run of rows where the road reaches much further
sideways from the route's column than it does next to the vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RoadColours:
    """Prototype colours: ``road_rgb`` and ``background_rgb`` (3,) float32."""

    road_rgb: np.ndarray
    background_rgb: np.ndarray

    @classmethod
    def from_map(cls, map_rgb: np.ndarray, route_px: np.ndarray) -> RoadColours:
        """Road colour = median under the route points; background = median of the map."""
        h, w = map_rgb.shape[:2]
        uv = np.round(route_px).astype(np.int64)
        ok = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
        road = np.median(map_rgb[uv[ok, 1], uv[ok, 0]], axis=0) if ok.any() else np.array([255.0, 255, 255])
        step = max(1, int(np.sqrt(h * w / 40_000)))
        bg = np.median(map_rgb[::step, ::step].reshape(-1, 3), axis=0)
        return cls(np.asarray(road, np.float32), np.asarray(bg, np.float32))

    def mask(self, rgb: np.ndarray, max_dist: float = 60.0) -> np.ndarray:
        """(H, W) bool road mask of an RGB image."""
        px = rgb.astype(np.float32)
        d_road = np.abs(px - self.road_rgb).sum(axis=2)
        d_bg = np.abs(px - self.background_rgb).sum(axis=2)
        return (d_road < d_bg) & (d_road < max_dist)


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
                        min_ahead_m: float = 2.0, side_m: float = 4.0) -> JunctionAhead | None:
    """The first junction ahead of ``row_vehicle`` on the road mask of a heading-up crop.

    ``col``: the route's column; a row is part of a junction when the road reaches at
    least ``side_m`` further left or right than next to the vehicle.
    """
    run_l, run_r = _side_runs(road, int(round(col)))
    r0 = int(np.clip(round(row_vehicle), 0, road.shape[0] - 1))
    near = slice(max(r0 - int(2 * px_per_m), 0), r0 + 1)
    if not road[near, int(np.clip(round(col), 0, road.shape[1] - 1))].any():
        return None  # the route column is off the road here: no reference width
    base_l, base_r = np.median(run_l[near]), np.median(run_r[near])
    extra = side_m * px_per_m
    wide_l = run_l > base_l + extra
    wide_r = run_r > base_r + extra
    wide = wide_l | wide_r
    rows = np.arange(r0, -1, -1)  # walking ahead = up the image
    start = int(min_ahead_m * px_per_m)
    k = start
    while k < len(rows) and not wide[rows[k]]:
        k += 1
    if k >= len(rows):
        return None
    e = k
    while e + 1 < len(rows) and wide[rows[e + 1]]:
        e += 1
    block = rows[k:e + 1]
    centre = float(block.mean())
    if e == len(rows) - 1:  # cut by the crop's top edge: assume a cross road as wide as ours
        width = float(base_l + base_r)
        centre = float(rows[k]) - min(width, float(len(block))) / 2.0
    return JunctionAhead(centre, (row_vehicle - centre) / px_per_m, bool(wide_l[block].mean() > 0.5),
                         bool(wide_r[block].mean() > 0.5))
