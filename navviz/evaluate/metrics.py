"""The paper's path metrics: IOU, cover_rate, dyaw; the turn a path takes; the interval of a rate.

The path metrics take boolean masks ``(H, W)``; for a prediction that is ``path_mask(prob)``, the
thresholded probability cut to the one region the vehicle drives into (``navviz.model.path``).
``dyaw`` and ``turn_direction`` also need the camera calibration to project the path
centre line onto the flat ground (vehicle frame).

Definitions (the paper, "Evaluation Metrics"):
- ``iou`` = |pred AND real| / |pred OR real|.
- centre line of a mask = for each image row with path pixels, the mean column.
- ``cover_rate`` = share of the predicted centre-line pixels that lie inside the real mask;
  ``cover_misses`` splits the rest into rows beyond the real mask's far end and rows beside it.
- ``dyaw`` = |yaw(pred centre line) - yaw(real centre line)| in degrees, where the yaw of a
  centre line is the heading, in the vehicle frame, of the chord from its nearest to its
  farthest ground point within ``max_range_m``.
"""

from __future__ import annotations

import numpy as np

from navviz.directions import Direction
from navviz.geometry import pixels_to_ground
from navviz.model.path import PATH_THRESHOLD, path_mask
from navviz.model.preprocess import resize_mask, upsample_prob
from navviz.session import Calibration

__all__ = ["PATH_THRESHOLD", "centre_line", "cover_misses", "cover_rate", "dyaw", "ground_centre_line", "iou",
           "label_ceiling", "path_mask", "path_yaw", "turn_direction", "wilson_interval"]



def iou(pred: np.ndarray, real: np.ndarray) -> float:
    """Intersection over union of two (H, W) bool masks; 1.0 when both are empty."""
    pred, real = np.asarray(pred, bool), np.asarray(real, bool)
    union = np.count_nonzero(pred | real)
    return 1.0 if union == 0 else np.count_nonzero(pred & real) / union


def centre_line(mask: np.ndarray) -> np.ndarray:
    """(n, 2) float pixels (u, v): the mean column of each row with path pixels, bottom row first."""
    mask = np.asarray(mask, bool)
    counts = mask.sum(axis=1)
    rows = np.nonzero(counts)[0][::-1]
    if len(rows) == 0:
        return np.zeros((0, 2))
    cols = np.arange(mask.shape[1], dtype=np.float64)
    u = (mask[rows] * cols).sum(axis=1) / counts[rows]
    return np.stack([u, rows.astype(np.float64)], axis=1)


def _centre_line_hits(pred: np.ndarray, real: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``v`` of the predicted centre line and whether each of its pixels lies in ``real``."""
    line = centre_line(pred)
    u = np.clip(np.round(line[:, 0]).astype(int), 0, real.shape[1] - 1)
    v = line[:, 1].astype(int)
    return v, real[v, u]


def cover_rate(pred: np.ndarray, real: np.ndarray) -> float:
    """Share of the predicted centre line inside the real mask; NaN if nothing is predicted."""
    _, hit = _centre_line_hits(pred, np.asarray(real, bool))
    return float(hit.mean()) if len(hit) else float("nan")


def cover_misses(pred: np.ndarray, real: np.ndarray) -> tuple[float, float]:
    """Where the predicted centre line leaves the real mask, as shares of its pixels:
    (beyond, within). ``beyond``: rows above the real mask's top row, where the weak label
    knows nothing (its length limit, an occluder); ``within``: rows the real mask spans,
    where the line is beside it. ``cover_rate + beyond + within == 1``; NaNs if nothing is predicted."""
    real = np.asarray(real, bool)
    v, hit = _centre_line_hits(pred, real)
    if len(v) == 0:
        return float("nan"), float("nan")
    miss = ~hit
    rows = np.nonzero(real.any(axis=1))[0]
    top = int(rows.min()) if len(rows) else real.shape[0]
    beyond = miss & (v < top)
    return float(beyond.mean()), float((miss & ~beyond).mean())


def label_ceiling(real: np.ndarray, input_hw: tuple[int, int]) -> np.ndarray:
    """The best path probability a network of input size ``input_hw`` can give for the
    weak label ``real`` (H, W): the label as its training target (resized to the network
    size) brought back to the image size as the predictor brings its output. Its metrics
    are the ceiling that the network's resolution sets."""
    small = resize_mask(real, input_hw).astype(np.float32)
    return upsample_prob(small, np.asarray(real).shape)


def ground_centre_line(mask: np.ndarray, calibration: Calibration, max_range_m: float = 25.0) -> np.ndarray:
    """The centre line projected onto the ground: (n, 2) vehicle x, y metres, near to far."""
    line = centre_line(mask)
    if len(line) == 0:
        return np.zeros((0, 2))
    xy, hit = pixels_to_ground(line + 0.5, calibration.K, calibration.T_vehicle_camera)
    xy = xy[hit]
    return xy[np.linalg.norm(xy, axis=1) <= max_range_m]


def path_yaw(mask: np.ndarray, calibration: Calibration, max_range_m: float = 25.0) -> float:
    """Heading (radians, vehicle frame, CCW from forward) of a mask's ground centre line; NaN if too short."""
    xy = ground_centre_line(mask, calibration, max_range_m)
    if len(xy) < 2:
        return float("nan")
    d = xy[-1] - xy[0]
    if np.hypot(*d) < 1.0:
        return float("nan")
    return float(np.arctan2(d[1], d[0]))


def dyaw(pred: np.ndarray, real: np.ndarray, calibration: Calibration, max_range_m: float = 25.0) -> float:
    """Absolute yaw difference of the two ground centre lines, degrees; NaN if either is missing."""
    a, b = path_yaw(pred, calibration, max_range_m), path_yaw(real, calibration, max_range_m)
    if np.isnan(a) or np.isnan(b):
        return float("nan")
    return float(np.degrees(abs((a - b + np.pi) % (2 * np.pi) - np.pi)))


def turn_direction(mask: np.ndarray, calibration: Calibration, threshold_deg: float = 20.0,
                   max_range_m: float = 25.0) -> Direction | None:
    """Which way a predicted path goes: the yaw of its centre line against +/- ``threshold_deg``."""
    yaw = path_yaw(mask, calibration, max_range_m)
    if np.isnan(yaw):
        return None
    deg = np.degrees(yaw)
    return "left" if deg > threshold_deg else "right" if deg < -threshold_deg else "straight"


def wilson_interval(hits: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a rate of ``hits`` in ``n`` trials, as shares (scipy's
    ``binomtest(...).proportion_ci``). For the compliance probes: 21 probes move by 4.8 points
    a probe, so the report says how far a rate measured on so few can lie from the model's true one."""
    if n <= 0 or not 0 <= hits <= n:
        raise ValueError(f"wilson_interval: need 0 <= hits <= n and n > 0, got {hits} of {n}")
    from scipy.stats import binomtest  # here: scipy.stats takes a while to import, and only reports need it

    ci = binomtest(hits, n).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)
