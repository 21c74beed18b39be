"""Path probability image -> vehicle-frame ground grid (flat ground) and laser -> grid.

For the plane z = 0 the camera is a homography, so the path layer is one
``cv2.warpPerspective`` of the image with the matrix taking grid (column, row) to image
pixels: ``M = H_image_ground @ A_vehicle_cell`` (exact, bilinear sampling at the cell
centres). With lens distortion the same sampling goes through ``cv2.remap`` with maps
from ``cv2.projectPoints``. A cell is *visible* when its centre projects inside the
image, in front of the camera and within ``max_range_m`` of the vehicle origin.
"""

from __future__ import annotations

import cv2
import numpy as np

from navviz.costmap.grid import GridConfig
from navviz.labels.projection import (
    MIN_DEPTH_M,
    PIXEL_CENTRE,
    ground_to_image_homography,
    has_distortion,
    project_vehicle_points,
)
from navviz.session import Calibration


def grid_to_image_matrix(calibration: Calibration, grid: GridConfig) -> np.ndarray:
    """(3, 3) M with [u, v, 1]^T ~ M @ [iy, ix, 1]^T (undistorted pinhole, continuous image
    coordinates of K), third row = camera depth."""
    return ground_to_image_homography(calibration) @ grid.cell_to_vehicle()


def _to_index(M: np.ndarray) -> np.ndarray:
    """The same matrix in pixel-index coordinates (pixel centres at integers), as cv2 samples."""
    S = np.array([[1.0, 0.0, -PIXEL_CENTRE], [0.0, 1.0, -PIXEL_CENTRE], [0.0, 0.0, 1.0]])
    return S @ M


def _visible(calibration: Calibration, grid: GridConfig, max_range_m: float, uv: np.ndarray,
             depth: np.ndarray) -> np.ndarray:
    h, w = calibration.image_hw
    x, y = grid.centres()
    rng = np.hypot(x[:, None], y[None, :])
    return ((depth > MIN_DEPTH_M) & (uv[..., 0] >= 0) & (uv[..., 0] < w) & (uv[..., 1] >= 0)
            & (uv[..., 1] < h) & (rng <= max_range_m))


def cell_pixels(calibration: Calibration, grid: GridConfig) -> tuple[np.ndarray, np.ndarray]:
    """Image pixel of every cell centre: ``uv: (X, Y, 2) float32`` and ``depth: (X, Y) float32``
    (camera z, metres; <= 0 behind the camera). Honours distortion."""
    X, Y = grid.shape
    x, y = grid.centres()
    pts = np.zeros((X, Y, 3))
    pts[..., 0], pts[..., 1] = x[:, None], y[None, :]
    if has_distortion(calibration):
        uv, depth, _ = project_vehicle_points(pts.reshape(-1, 3), calibration)
        return uv.reshape(X, Y, 2), depth.reshape(X, Y)
    M = grid_to_image_matrix(calibration, grid)
    iy, ix = np.meshgrid(np.arange(Y), np.arange(X))
    q = np.stack([iy, ix, np.ones_like(ix)], axis=-1).astype(np.float64) @ M.T
    depth = q[..., 2]
    safe = np.where(np.abs(depth) < 1e-9, 1e-9, depth)
    return (q[..., :2] / safe[..., None]).astype(np.float32), depth.astype(np.float32)


def visible_cells(calibration: Calibration, grid: GridConfig, max_range_m: float) -> np.ndarray:
    """(X, Y) bool: cells whose centre the camera sees on the ground within ``max_range_m``."""
    uv, depth = cell_pixels(calibration, grid)
    return _visible(calibration, grid, max_range_m, uv, depth)


def path_to_ground(
    path_prob: np.ndarray, calibration: Calibration, grid: GridConfig, max_range_m: float = 30.0
) -> tuple[np.ndarray, np.ndarray]:
    """Sample a path probability image ``(H, W) float32`` at the ground cells.

    Returns ``layer: (X, Y) float32`` (0 where not visible) and ``visible: (X, Y) bool``.
    """
    img = np.ascontiguousarray(path_prob, dtype=np.float32)
    if img.shape != tuple(calibration.image_hw):
        raise ValueError(f"path_prob: expected {calibration.image_hw}, got {img.shape}")
    X, Y = grid.shape
    uv, depth = cell_pixels(calibration, grid)
    if has_distortion(calibration):
        idx = uv - np.float32(PIXEL_CENTRE)
        layer = cv2.remap(img, idx[..., 0], idx[..., 1], cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    else:
        layer = cv2.warpPerspective(img, _to_index(grid_to_image_matrix(calibration, grid)), (Y, X),
                                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, borderMode=cv2.BORDER_REPLICATE)
    visible = _visible(calibration, grid, max_range_m, uv, depth)
    return np.where(visible, layer, np.float32(0.0)), visible


def cast_obstacles(
    points_vehicle_m: np.ndarray, grid: GridConfig, min_z_m: float, max_z_m: float
) -> np.ndarray:
    """(X, Y) int32 count of laser points ``(M, 3)`` with ``min_z_m <= z <= max_z_m`` per cell."""
    pts = np.asarray(points_vehicle_m, dtype=np.float32).reshape(-1, 3)
    keep = (pts[:, 2] >= min_z_m) & (pts[:, 2] <= max_z_m)
    ixy, inside = grid.cell_of(pts[keep, :2])
    X, Y = grid.shape
    flat = ixy[inside, 0] * Y + ixy[inside, 1]
    return np.bincount(flat, minlength=X * Y).reshape(X, Y).astype(np.int32)
