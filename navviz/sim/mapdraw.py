"""The plan-view map in the style of a public web map, and the route a person draws on it.

The map is drawn from the world at ``MAP_RES_M`` per pixel: light land, green grass,
white roads with a grey casing, beige buildings. The drawn route follows the lane the
vehicle will drive, displaced by a smooth error of about ``error_m`` and sampled coarsely;
its arc length is tied to the true path through the shared vertex parameterisation.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from navviz.geometry import wrap_angle
from navviz.maps.handdrawn import smooth_lateral_error as smooth_error
from navviz.session import DrawnRoute, Georef, HeadingLabel
from navviz.session import classes as C
from navviz.sim.paths import LanePath
from navviz.sim.world import World

MAP_RES_M = 0.5
LAND, GREEN, ROAD, CASING = (242, 239, 233), (205, 232, 190), (255, 255, 255), (188, 186, 182)
BUILDING, BUILDING_EDGE = (217, 208, 201), (190, 176, 165)


def draw_map(world: World) -> tuple[np.ndarray, Georef]:
    """(H, W, 3) uint8 RGB map image of the world and its georeference (pixel corners)."""
    k = int(round(MAP_RES_M / world.res_m))
    g = world.ground_class[k // 2 :: k, k // 2 :: k]
    img = np.empty((*g.shape, 3), np.uint8)
    img[:] = LAND
    img[g == C.GRASS] = GREEN
    road = np.isin(g, (C.ROAD, C.LANE_MARKING)).astype(np.uint8)
    img[road > 0] = ROAD
    casing = cv2.dilate(road, np.ones((3, 3), np.uint8)) & ~road.astype(bool)
    img[casing.astype(bool)] = CASING
    b = world.static
    for corners in b.corners_xy()[b.cls == C.BUILDING]:
        pts = np.round((corners - world.x0_y0) / MAP_RES_M).astype(np.int32)
        cv2.fillPoly(img, [pts], BUILDING)
        cv2.polylines(img, [pts], True, BUILDING_EDGE, 1)
    img = np.ascontiguousarray(img[::-1])
    x0, y0 = world.x0_y0
    A = np.array([[MAP_RES_M, 0.0, x0], [0.0, -MAP_RES_M, y0 + img.shape[0] * MAP_RES_M]])
    return img, Georef(A, (30.2655, 120.1230))


@dataclass(frozen=True)
class RouteDrawing:
    """A drawn route and its tie to the true path: ``xy_m (K, 2)`` drawn vertices in world
    metres, ``true_s_m (K,)`` the true-path arc length each vertex was drawn for,
    ``drawn_s_m (K,)`` arc length along the drawn polyline, ``offset_m (K,)`` the lateral error."""

    route: DrawnRoute
    xy_m: np.ndarray
    true_s_m: np.ndarray
    drawn_s_m: np.ndarray
    offset_m: np.ndarray

    def drawn_s_of(self, true_s_m: np.ndarray) -> np.ndarray:
        """Arc length along the drawn route for true-path arc lengths (the shared parameterisation)."""
        return np.interp(true_s_m, self.true_s_m, self.drawn_s_m)


def heading_labels(heading_rad: np.ndarray, s_m: np.ndarray, tol_rad: float = np.radians(6), min_len_m: float = 25.0) -> tuple[HeadingLabel, ...]:
    """Labels on runs of vertices whose true heading stays within ``tol_rad`` for ``min_len_m``."""
    out, start = [], 0
    for k in range(1, len(heading_rad) + 1):
        if k == len(heading_rad) or abs(wrap_angle(heading_rad[k] - heading_rad[start])) > tol_rad:
            if s_m[k - 1] - s_m[start] >= min_len_m:
                mean = float(np.arctan2(np.sin(heading_rad[start:k]).mean(), np.cos(heading_rad[start:k]).mean()))
                out.append(HeadingLabel(start, k - 1, mean))
            start = k
    return tuple(out)


def draw_route(path: LanePath, s_from_m: float, s_to_m: float, georef: Georef, error_m: float,
               spacing_m: tuple[float, float], rng: np.random.Generator) -> RouteDrawing:
    """Draw the stretch ``s_from_m..s_to_m`` of ``path`` as a person would on the map."""
    s = [s_from_m]
    while s[-1] < s_to_m:
        s.append(min(s[-1] + rng.uniform(*spacing_m), s_to_m))
    s_v = np.array(s)
    xy, h = path.at(s_v)
    off = smooth_error(s_v, error_m, rng) if error_m > 0 else np.zeros_like(s_v)
    drawn = xy + off[:, None] * np.stack([-np.sin(h), np.cos(h)], 1)
    drawn_s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(drawn, axis=0), axis=1))])
    route = DrawnRoute(georef.world_to_px(drawn), heading_labels(h, s_v))
    return RouteDrawing(route, drawn, s_v, drawn_s, off)
