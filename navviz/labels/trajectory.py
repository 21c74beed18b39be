"""The vehicle's future trajectory seen from one frame: the weak label's centre line.

The precise (D-GPS) poses from the frame's timestamp onwards are moved into that frame's
vehicle frame (x forward, y left, metres) and cut by arc length. The labels, the cost-map
NLL (the paper's Table III) and the planner's deviation all use it.
"""

from __future__ import annotations

import numpy as np

from navviz.geometry import world_to_vehicle_2d
from navviz.session import Session


def arc_length(xy: np.ndarray) -> np.ndarray:
    """Cumulative arc length (n,) metres of a polyline ``xy: (n, 2)``, starting at 0."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    if len(xy) == 0:
        return np.zeros(0)
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])


def cut_polyline(xy: np.ndarray, max_distance_m: float) -> np.ndarray:
    """The first ``max_distance_m`` metres of a polyline (n, 2); the end point is interpolated."""
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    s = arc_length(xy)
    if len(xy) == 0 or s[-1] <= max_distance_m:
        return xy
    k = int(np.searchsorted(s, max_distance_m, side="right"))  # s[k-1] <= max < s[k]
    f = (max_distance_m - s[k - 1]) / max(s[k] - s[k - 1], 1e-12)
    end = xy[k - 1] + f * (xy[k] - xy[k - 1])
    return np.vstack([xy[:k], end[None]])


def resample_polyline(xy: np.ndarray, spacing_m: float) -> np.ndarray:
    """Points every ``spacing_m`` metres of arc length along ``xy: (n, 2)``; the first and
    the last point are kept (the last step may be shorter), so the length is preserved.

    Repeated points (a stopped vehicle) collapse, so each metre counts once.
    """
    if spacing_m <= 0:
        raise ValueError(f"spacing_m must be > 0, got {spacing_m}")
    xy = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    s = arc_length(xy)
    if len(xy) < 2 or s[-1] == 0:
        return xy[:1].copy()
    keep = np.concatenate([[True], np.diff(s) > 1e-9])
    xy, s = xy[keep], s[keep]
    t = np.arange(0.0, s[-1] + 1e-9, spacing_m)
    if s[-1] - t[-1] > 1e-6:
        t = np.append(t, s[-1])
    return np.stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])], axis=1)


def future_trajectory_from_poses(
    pose_stamp_s: np.ndarray, poses_xyz_yaw: np.ndarray, t0_s: float, max_distance_m: float,
    spacing_m: float | None = None,
) -> np.ndarray:
    """Trajectory (n, 2) float64 after time ``t0_s`` in the vehicle frame of the pose at ``t0_s``.

    ``pose_stamp_s: (P,)`` and ``poses_xyz_yaw: (P, 4)`` are the precise poses (world ENU,
    yaw CCW). The first point is (0, 0); the polyline is cut at ``max_distance_m`` of arc
    length and, when ``spacing_m`` is given, resampled evenly along it.
    """
    ps, P = _window(np.asarray(pose_stamp_s), np.asarray(poses_xyz_yaw), t0_s, max_distance_m)
    ps, P = np.asarray(ps, dtype=np.float64), np.asarray(P, dtype=np.float64)
    yaw = np.unwrap(P[:, 3])
    x0, y0, yaw0 = np.interp(t0_s, ps, P[:, 0]), np.interp(t0_s, ps, P[:, 1]), np.interp(t0_s, ps, yaw)
    later = ps > t0_s
    world = np.vstack([[x0, y0], P[later, :2]])
    xy = world_to_vehicle_2d(world, np.array([x0, y0, yaw0]))
    xy = cut_polyline(xy, max_distance_m)
    return resample_polyline(xy, spacing_m) if spacing_m else xy


def _window(ps: np.ndarray, P: np.ndarray, t0_s: float, max_distance_m: float) -> tuple[np.ndarray, np.ndarray]:
    """The poses that a future from ``t0_s`` over ``max_distance_m`` reads: from the one at or
    before ``t0_s`` until the path behind them is longer than ``max_distance_m`` (the cost of a
    frame then does not grow with the drive; the yaw is unwrapped over the window only, which
    changes it by whole turns)."""
    k = int(np.searchsorted(ps, t0_s, side="right"))
    lo, n, m = max(k - 1, 0), len(ps), 64
    while True:
        hi = min(n, k + m)
        d = np.linalg.norm(np.diff(np.asarray(P[lo:hi, :2], np.float64), axis=0), axis=1).sum() if hi - lo > 1 else 0.0
        if hi == n or d > max_distance_m + 1.0:
            return ps[lo:hi], P[lo:hi]
        m *= 4


def future_trajectory_vehicle(
    session: Session, frame: int, max_distance_m: float, spacing_m: float | None = None
) -> np.ndarray:
    """The human trajectory after frame ``frame``: (n, 2) float64 x, y metres in its vehicle frame.

    Starts at (0, 0) (the vehicle's rear axle at the frame time) and follows the precise
    poses for ``max_distance_m`` metres of arc length (less at the end of a drive);
    ``spacing_m`` resamples it evenly (e.g. the cost-map cell size for the NLL).
    """
    if not 0 <= frame < session.num_frames:
        raise IndexError(f"frame {frame} outside 0..{session.num_frames - 1} of {session.folder}")
    t0 = float(session.frame_stamp_s[frame])
    return future_trajectory_from_poses(session.pose_stamp_s, session.poses_xyz_yaw, t0, max_distance_m, spacing_m)
