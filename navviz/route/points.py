"""Route points R_d: the drawn route resampled at a fixed spacing along its arc length.

The paper discretises the drawn route R into route points R_d; here the polyline (map
pixels) is turned into world metres with the georeference and resampled every
``spacing_m`` metres. Each point keeps its arc length ``s_m`` along the drawn polyline and
a heading: the heading label's where a label covers the drawn segment it lies on, else the
local direction of the polyline.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.errors import NavvizError
from navviz.session.layout import DrawnRoute
from navviz.session.manifest import Georef

MAX_ROUTE_POINTS = 2_000_000  # 4000 km at 2 m: far beyond any drive


@dataclass(frozen=True)
class RoutePoints:
    """Route points in driving order.

    xy_m: (K, 2) float64 world ENU metres; px: (K, 2) float64 map pixels (u, v);
    s_m: (K,) float64 arc length along the drawn route, metres, increasing from 0;
    heading_rad: (K,) float64 driving heading (ENU, CCW from x) at each point.
    """

    xy_m: np.ndarray
    px: np.ndarray
    s_m: np.ndarray
    heading_rad: np.ndarray

    def __len__(self) -> int:
        return len(self.s_m)

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])


def _polyline_arclength(xy: np.ndarray) -> np.ndarray:
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    return np.concatenate([[0.0], np.cumsum(seg)])


def _segment_headings(route: DrawnRoute, xy_m: np.ndarray) -> np.ndarray:
    """(K-1,) heading of each drawn segment: its label's where one covers it, else its direction."""
    d = np.diff(xy_m, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    for lab in route.heading_labels:
        if lab.end > lab.start:
            heading[lab.start:lab.end] = lab.heading_rad
    return heading


def route_points(route: DrawnRoute, georef: Georef, spacing_m: float = 2.0) -> RoutePoints:
    """Resample ``route`` every ``spacing_m`` metres (the last point is the route's end).

    Raises NavvizError when the spacing is not positive or the route has no length.
    """
    if not spacing_m > 0:
        raise NavvizError(f"route spacing must be > 0 m, got {spacing_m}")
    drawn_xy = georef.px_to_world(route.points_px)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(drawn_xy, axis=0), axis=1) > 1e-9])
    if keep.sum() < 2:
        raise NavvizError("the drawn route has zero length")
    drawn_s = _polyline_arclength(drawn_xy)
    seg_heading = _segment_headings(route, drawn_xy)
    length = drawn_s[-1]
    if not np.isfinite(length) or length / spacing_m > MAX_ROUTE_POINTS:
        raise NavvizError(f"the drawn route ({length:.0f} m) at {spacing_m:g} m spacing gives more than "
                          f"{MAX_ROUTE_POINTS} route points")
    n = max(1, int(np.ceil(length / spacing_m - 1e-9)))
    s = np.linspace(0.0, length, n + 1)  # spacing length / n <= spacing_m
    xy = np.stack([np.interp(s, drawn_s, drawn_xy[:, 0]), np.interp(s, drawn_s, drawn_xy[:, 1])], 1)
    seg = np.clip(np.searchsorted(drawn_s, s, side="right") - 1, 0, len(drawn_xy) - 2)
    # a zero-length drawn segment has no direction: take the next one with length
    seg_len = np.diff(drawn_s)
    for k in np.flatnonzero(seg_len[seg] <= 1e-9):
        nz = np.flatnonzero(seg_len > 1e-9)
        seg[k] = nz[np.argmin(np.abs(nz - seg[k]))]
    heading = seg_heading[seg]
    return RoutePoints(xy_m=xy, px=georef.world_to_px(xy), s_m=s, heading_rad=heading)
