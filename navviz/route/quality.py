"""Alignment quality against ground truth: along-track error and heading flips.

Cross-track distance is not a score here (a frame matched 30 m down the road can still be
0.5 m from the route); the along-track error |s_aligned - s_true| is.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from navviz.geometry import wrap_angle


@dataclass(frozen=True)
class AlignmentQuality:
    """Along-track error in metres over all frames and the share of flipped headings."""

    frames: int
    mean_m: float
    p95_m: float
    max_m: float
    within_2m_pct: float
    within_5m_pct: float
    within_10m_pct: float
    heading_flipped_pct: float  # frames whose aligned heading is > 90 deg off the driving heading

    def to_dict(self) -> dict:
        return asdict(self)

    def summary(self) -> str:
        return (f"along-track error over {self.frames} frames: mean {self.mean_m:.2f} m, p95 {self.p95_m:.2f} m, "
                f"max {self.max_m:.2f} m; within 2/5/10 m: {self.within_2m_pct:.2f} / {self.within_5m_pct:.2f} / "
                f"{self.within_10m_pct:.2f} %; heading flipped > 90 deg: {self.heading_flipped_pct:.2f} %")


def alignment_quality(s_aligned_m: np.ndarray, s_true_m: np.ndarray, heading_aligned_rad: np.ndarray,
                      heading_true_rad: np.ndarray) -> AlignmentQuality:
    """Quality of (N,) aligned arc lengths and headings against (N,) truth."""
    err = np.abs(np.asarray(s_aligned_m, np.float64) - np.asarray(s_true_m, np.float64))
    flip = np.abs(wrap_angle(np.asarray(heading_aligned_rad) - np.asarray(heading_true_rad))) > np.pi / 2
    pct = lambda mask: float(100.0 * np.mean(mask))  # noqa: E731
    return AlignmentQuality(
        frames=len(err), mean_m=float(err.mean()), p95_m=float(np.percentile(err, 95)), max_m=float(err.max()),
        within_2m_pct=pct(err <= 2.0), within_5m_pct=pct(err <= 5.0), within_10m_pct=pct(err <= 10.0),
        heading_flipped_pct=pct(flip),
    )


def driving_heading(xy_m: np.ndarray, yaw_rad: np.ndarray | None = None, min_step_m: float = 0.05) -> np.ndarray:
    """(N,) true driving heading: the pose yaw when given, else the direction of travel
    (held over stops shorter than ``min_step_m``)."""
    if yaw_rad is not None:
        return np.asarray(yaw_rad, np.float64)
    d = np.gradient(np.asarray(xy_m, np.float64), axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    moving = np.linalg.norm(d, axis=1) > min_step_m
    if moving.any():
        idx = np.maximum.accumulate(np.where(moving, np.arange(len(h)), 0))
        h = h[idx]
    return h
