"""Time matching shared by the importers: sorted stamps, nearest scan, interpolated pose.

A camera frame gets the laser scan nearest in time (refused beyond ``max_scan_offset_s``)
and the precise pose interpolated at its stamp (refused where the poses around it are more
than ``max_pose_gap_s`` apart). Frames before the first or after the last pose are dropped.
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence

import cv2
import numpy as np
import numpy.typing as npt


def first_unsorted(stamp_s: np.ndarray) -> int | None:
    """Index of the first stamp that does not increase (a clock jump back or unsorted messages)."""
    bad = np.flatnonzero(np.diff(np.asarray(stamp_s, np.float64)) <= 0)
    return int(bad[0]) + 1 if len(bad) else None


def interp_xyz_yaw(pose_t: np.ndarray, xyz_yaw: np.ndarray, t: npt.ArrayLike, unwrapped: bool = False) -> np.ndarray:
    """Poses ``(P, 4)`` at stamps ``pose_t (P,)`` linearly interpolated at ``t (n,)``; yaw is
    unwrapped first (pass ``unwrapped=True`` when it already is, to skip that O(P) step)."""
    t = np.atleast_1d(np.asarray(t, np.float64))
    out = np.empty((len(t), 4))
    for k in range(3):
        out[:, k] = np.interp(t, pose_t, xyz_yaw[:, k])
    yaw = xyz_yaw[:, 3] if unwrapped else np.unwrap(xyz_yaw[:, 3])
    out[:, 3] = (np.interp(t, pose_t, yaw) + np.pi) % (2 * np.pi) - np.pi
    return out


def pose_at(pose_t: Sequence[float], rows: Sequence[Sequence[float]], t: float) -> tuple[float, ...]:
    """One pose ``(x, y, z, yaw_unwrapped)`` linearly interpolated at ``t`` from ``rows`` (tuples)
    at ``pose_t``, clamped at the ends: ``np.interp``'s arithmetic for one stamp, in Python floats
    (a frame needs two; ``interp_xyz_yaw``'s array set-up costs more than the sums)."""
    k = bisect.bisect_right(pose_t, t)
    if k == 0:
        return tuple(rows[0])
    if k >= len(pose_t):
        return tuple(rows[-1])
    t0, t1, a, b = pose_t[k - 1], pose_t[k], rows[k - 1], rows[k]
    return tuple((b[i] - a[i]) / (t1 - t0) * (t - t0) + a[i] for i in range(4))


def T_between_planar(p_a: Sequence[float], p_b: Sequence[float]) -> np.ndarray:
    """(4, 4) ``T_a_b``: planar pose ``p_b`` (x, y, z, yaw) in the frame of planar pose ``p_a``."""
    c, s = np.cos(p_a[3]), np.sin(p_a[3])
    dx, dy, dz, dyaw = p_b[0] - p_a[0], p_b[1] - p_a[1], p_b[2] - p_a[2], p_b[3] - p_a[3]
    cd, sd = np.cos(dyaw), np.sin(dyaw)
    return np.array([[cd, -sd, 0.0, c * dx + s * dy], [sd, cd, 0.0, -s * dx + c * dy], [0.0, 0.0, 1.0, dz],
                     [0.0, 0.0, 0.0, 1.0]])


def pose_gap_at(pose_t: Sequence[float] | np.ndarray, t: float) -> float:
    """Length of the pose interval that brackets ``t`` (0 when ``t`` is a pose stamp).

    ``bisect``, not ``np.searchsorted``: numpy releases the GIL for the call, and getting it back
    from the bag-reading thread costs more than the search."""
    k = bisect.bisect_left(pose_t, t)
    if k < len(pose_t) and pose_t[k] == t:
        return 0.0
    if k == 0 or k == len(pose_t):
        return float("inf")
    return float(pose_t[k] - pose_t[k - 1])


def nearest(stamps: Sequence[float] | np.ndarray, t: float) -> tuple[int, float]:
    """Index of the stamp in sorted ``stamps`` nearest to ``t`` and its absolute offset, seconds."""
    k = bisect.bisect_left(stamps, t)
    cands = [j for j in (k - 1, k) if 0 <= j < len(stamps)]
    j = min(cands, key=lambda j: abs(stamps[j] - t))
    return j, float(abs(stamps[j] - t))


def median_rate_hz(stamp_s: np.ndarray, default: float = 10.0) -> float:
    """The rate of a stream from its median interval (``default`` for fewer than two stamps)."""
    d = np.diff(np.asarray(stamp_s, np.float64))
    d = d[d > 0]
    return float(1.0 / np.median(d)) if len(d) else default


def transform_points_fast(T: np.ndarray, points_m: np.ndarray) -> np.ndarray:
    """``(M, 3) float32`` points mapped by the rigid ``T (4, 4)``: cv2.transform, one pass in C
    (a tenth of numpy's matmul + add on a 30k-point scan)."""
    pts = np.ascontiguousarray(points_m, np.float32).reshape(-1, 1, 3)
    if len(pts) == 0:
        return np.zeros((0, 3), np.float32)
    return cv2.transform(pts, np.asarray(T[:3], np.float64)).reshape(-1, 3)
