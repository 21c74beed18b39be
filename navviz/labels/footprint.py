"""The ground band swept by a vehicle along a centre line, drawn into the camera image.

The band is the set of ground points within ``width_m / 2`` of the centre line (the
swept disc, so the ends are rounded). It is rasterised on a fine ground grid and looked
up at the ground point of every pixel (``pixel_ground_xy``), which is exact for a flat
ground and honours lens distortion. The weak labels use it with the driven trajectory;
the evaluation's geometric baseline uses it with the route placed by the GPS pose.
"""

from __future__ import annotations

import cv2
import numpy as np

from navviz.labels.projection import pixel_ground_xy
from navviz.labels.trajectory import cut_polyline
from navviz.session import Calibration

RASTER_M = 0.04  # ground raster cell: 4 cm, finer than a pixel out to ~25 m for a 648 px camera
_SHIFT = 4  # cv2 sub-pixel bits for the polyline vertices


def band_raster(
    centerline_xy_m: np.ndarray, width_m: float, cell_m: float = RASTER_M
) -> tuple[np.ndarray, np.ndarray]:
    """Rasterise the swept band of a centre line (n, 2) on a ground grid.

    Returns ``raster: (R, C) uint8`` (1 inside) whose cell (r, c) has its centre at
    ``origin_xy_m + (r, c) * cell_m`` along (x, y), and ``origin_xy_m: (2,)``.
    """
    xy = np.asarray(centerline_xy_m, dtype=np.float64).reshape(-1, 2)
    pad = width_m / 2 + 2 * cell_m
    lo = xy.min(axis=0) - pad
    shape = np.ceil((xy.max(axis=0) + pad - lo) / cell_m).astype(int) + 1
    raster = np.zeros((int(shape[0]), int(shape[1])), np.uint8)
    # cv2 points are (col, row) = (y index, x index)
    pts = np.round((xy - lo)[:, ::-1] / cell_m * (1 << _SHIFT)).astype(np.int32)
    thickness = max(1, int(round(width_m / cell_m)))
    if len(pts) == 1:
        cv2.circle(raster, tuple(pts[0]), thickness // 2 << _SHIFT, 1, -1, cv2.LINE_8, _SHIFT)
    else:
        cv2.polylines(raster, [pts.reshape(-1, 1, 2)], False, 1, thickness, cv2.LINE_8, _SHIFT)
    return raster, lo


def sample_raster(raster: np.ndarray, origin_xy_m: np.ndarray, cell_m: float, xy_m: np.ndarray) -> np.ndarray:
    """Nearest-cell lookup of ``raster`` at ground points ``xy_m: (..., 2)``; 0 outside."""
    idx = np.round((xy_m - origin_xy_m) / cell_m).astype(np.int64)
    r, c = idx[..., 0], idx[..., 1]
    inside = (r >= 0) & (r < raster.shape[0]) & (c >= 0) & (c < raster.shape[1])
    out = np.zeros(xy_m.shape[:-1], dtype=raster.dtype)
    out[inside] = raster[r[inside], c[inside]]
    return out


def footprint_mask(
    centerline_vehicle_xy_m: np.ndarray, width_m: float, calibration: Calibration, max_distance_m: float,
    pixel_ground: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """(H, W) bool: pixels whose flat-ground point lies in the band swept along the centre line.

    ``centerline_vehicle_xy_m: (n, 2)`` vehicle-frame metres is cut at ``max_distance_m`` of
    arc length; pixels whose ground point is farther than ``max_distance_m`` from the
    vehicle origin are left out too. ``pixel_ground`` is ``pixel_ground_xy(calibration)``
    when the caller has it already (it costs a few ms per call otherwise).
    """
    if width_m <= 0 or max_distance_m <= 0:
        raise ValueError(f"width_m and max_distance_m must be > 0, got {width_m}, {max_distance_m}")
    h, w = calibration.image_hw
    xy = cut_polyline(centerline_vehicle_xy_m, max_distance_m)
    if len(xy) == 0:
        return np.zeros((h, w), bool)
    ground_xy, _, hit = pixel_ground if pixel_ground is not None else pixel_ground_xy(calibration)
    raster, origin = band_raster(xy, width_m)
    inside = sample_raster(raster, origin, RASTER_M, ground_xy.astype(np.float64)) > 0
    near = np.hypot(ground_xy[..., 0], ground_xy[..., 1]) <= max_distance_m
    return inside & hit & near
