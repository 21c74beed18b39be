"""Localization from the low-cost GPS alone: the fix, the heading of its track, the route near it.

What a vehicle without precise localization knows at a frame: the GPS fixes up to the
frame's time (none after it) and the drawn route. No precise pose and no DTW alignment
enters here, so an instruction placed with ``gps_only_pose`` measures navigation without
precise localization end to end.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from navviz.errors import NavvizError
from navviz.geometry import wrap_angle
from navviz.route.points import RoutePoints

if TYPE_CHECKING:
    from navviz.session import Session

TRACK_SPAN_M = 10.0  # the heading is taken over at least this much GPS track
TRACK_AGE_S = 15.0  # ... from fixes at most this old; else the route near the fix gives it
ROUTE_HEADING_TOL_RAD = np.radians(60.0)  # route points that face this far from the track are not "near"


def latest_fix(session: Session, frame: int) -> int:
    """Index of the last GPS fix at or before the frame's stamp (the first fix before any)."""
    t = float(session.frame_stamp_s[frame])
    return max(int(np.searchsorted(session.gps_stamp_s, t, side="right")) - 1, 0)


def track_heading(session: Session, k: int) -> float | None:
    """Heading (radians) of the GPS track ending at fix ``k``: from the latest fix at least
    TRACK_SPAN_M behind it and at most TRACK_AGE_S older; None if the track is too short."""
    enu, t = session.gps_enu_m, session.gps_stamp_s
    for j in range(k - 1, -1, -1):
        if t[k] - t[j] > TRACK_AGE_S:
            break
        d = enu[k] - enu[j]
        if float(np.hypot(*d)) >= TRACK_SPAN_M:
            return float(np.arctan2(d[1], d[0]))
    return None


def nearest_route_s(route: RoutePoints, xy_m: np.ndarray, heading_rad: float | None = None) -> float:
    """Arc length of the route point nearest ``xy_m``, among those facing within
    ROUTE_HEADING_TOL_RAD of ``heading_rad`` when one is given (so a revisit in the other
    direction is not taken)."""
    d = np.linalg.norm(route.xy_m - np.asarray(xy_m, np.float64), axis=1)
    if heading_rad is not None:
        facing = np.abs(wrap_angle(route.heading_rad - heading_rad)) <= ROUTE_HEADING_TOL_RAD
        if facing.any():
            d = np.where(facing, d, np.inf)
    return float(route.s_m[int(np.argmin(d))])


def gps_only_pose(session: Session, frame: int, route: RoutePoints) -> tuple[np.ndarray, float]:
    """(fix xy (2,) metres, heading radians) from the GPS alone: the latest fix, the heading of
    its track, or (track too short: stopped, or the drive's first seconds) the heading of the
    route point nearest the fix."""
    if len(session.gps_stamp_s) == 0:
        raise NavvizError(f"{session.folder}: no GPS fixes, so no gps_only condition")
    k = latest_fix(session, frame)
    xy = np.asarray(session.gps_enu_m[k], np.float64).copy()
    heading = track_heading(session, k)
    if heading is None:
        s = nearest_route_s(route, xy)
        heading = float(np.interp(s, route.s_m, np.unwrap(route.heading_rad)))
    return xy, float(wrap_angle(heading))


__all__ = ["gps_only_pose", "latest_fix", "nearest_route_s", "track_heading"]
