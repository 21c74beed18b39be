"""The geometric baseline: the route drawn where a pose says it is.

A precise-localization system transforms the reference route into the vehicle frame with
its pose and follows it. Given a (noisy, GPS-level) pose, ``route_in_vehicle`` does that
transform from the route point nearest the pose onwards, and ``geometric_path_mask``
draws the band it sweeps into the image with ``footprint_mask``: the evaluation compares
it with the learned path (IOU) and builds cost maps from it (trajectory NLL).
"""

from __future__ import annotations

import numpy as np

from navviz.geometry import world_to_vehicle_2d
from navviz.labels.footprint import footprint_mask
from navviz.labels.trajectory import arc_length, cut_polyline
from navviz.session import Calibration


def nearest_on_polyline(xy_m: np.ndarray, point_xy_m: np.ndarray, lo_s_m: float = -np.inf,
                        hi_s_m: float = np.inf) -> tuple[int, float]:
    """Segment index k and arc length (m) of the point of ``xy_m: (K, 2)`` nearest to
    ``point_xy_m``, searching only segments that overlap arc lengths ``lo_s_m..hi_s_m``."""
    s = arc_length(xy_m)
    a, b = xy_m[:-1], xy_m[1:]
    d = b - a
    L2 = np.maximum((d**2).sum(axis=1), 1e-12)
    t = np.clip(((point_xy_m - a) * d).sum(axis=1) / L2, 0.0, 1.0)
    dist = np.linalg.norm(a + t[:, None] * d - point_xy_m, axis=1)
    dist[(s[1:] < lo_s_m) | (s[:-1] > hi_s_m)] = np.inf
    k = int(np.argmin(dist))
    return k, float(s[k] + t[k] * np.sqrt(L2[k]))


def route_in_vehicle(
    route_xy_world_m: np.ndarray, pose_xy_yaw: np.ndarray, max_distance_m: float,
    near_s_m: float | None = None, search_window_m: float = 30.0,
) -> np.ndarray:
    """The route ahead of a pose, in that pose's vehicle frame: (n, 2) float64 metres.

    ``route_xy_world_m: (K, 2)`` world ENU route points in driving order; ``pose_xy_yaw:
    (3,)`` x, y metres and yaw radians (e.g. the GPS fix with a heading). The route starts
    at its point nearest the pose (within ``search_window_m`` of ``near_s_m`` of arc length
    when given, so loops and revisits pick the right pass) and runs ``max_distance_m``.
    """
    route = np.asarray(route_xy_world_m, dtype=np.float64).reshape(-1, 2)
    if len(route) < 2:
        raise ValueError(f"route_xy_world_m: expected (K >= 2, 2), got {route.shape}")
    pose = np.asarray(pose_xy_yaw, dtype=np.float64).reshape(3)
    lo, hi = (-np.inf, np.inf) if near_s_m is None else (near_s_m - search_window_m, near_s_m + search_window_m)
    k, s0 = nearest_on_polyline(route, pose[:2], lo, hi)
    s = arc_length(route)
    start = np.interp(s0, s, route[:, 0]), np.interp(s0, s, route[:, 1])
    ahead = np.vstack([start, route[k + 1:]])
    return cut_polyline(world_to_vehicle_2d(ahead, pose), max_distance_m)


def geometric_path_mask(
    route_xy_world_m: np.ndarray, pose_xy_yaw: np.ndarray, calibration: Calibration,
    width_m: float = 1.6, max_distance_m: float = 30.0, near_s_m: float | None = None,
) -> np.ndarray:
    """(H, W) bool: the route placed by ``pose_xy_yaw`` and swept ``width_m`` wide, in the image."""
    centre = route_in_vehicle(route_xy_world_m, pose_xy_yaw, max_distance_m, near_s_m)
    return footprint_mask(centre, width_m, calibration, max_distance_m)
