"""Path probability image -> vehicle-frame ground grid (flat ground) and laser -> grid.

For the plane z = 0 the camera is a homography, so the path layer is one
``cv2.warpPerspective`` of the image with the matrix taking grid (column, row) to image
pixels: ``M = H_image_ground @ A_vehicle_cell`` (exact, bilinear sampling at the cell
centres). With lens distortion the same sampling goes through ``cv2.remap`` with maps
from ``cv2.projectPoints``. A cell is *visible* when its centre projects inside the
image, in front of the camera and within ``max_range_m`` of the vehicle origin.
"""

from __future__ import annotations

from dataclasses import dataclass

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


@dataclass(frozen=True)
class GroundProjection:
    """Where each grid cell lies in the image, computed once per (calibration, grid).

    ``warp``: (3, 3) grid (column, row) -> pixel-index matrix for ``cv2.warpPerspective``
    (None with distortion, then ``map_uv: (X, Y, 2) float32`` pixel-index coordinates
    for ``cv2.remap``); ``visible: (X, Y) bool`` cells the camera sees within range;
    ``near: (X, Y) bool`` unseen cells at most ``near_fill_m`` behind the nearest visible
    cell of their grid column (the ground between the vehicle and the bottom of the view),
    ``near_source: (n,) int64`` the flat index of that visible cell for each of them.
    """

    image_hw: tuple[int, int]
    grid: GridConfig
    warp: np.ndarray | None
    map_uv: np.ndarray | None
    visible: np.ndarray
    near: np.ndarray
    near_source: np.ndarray

    def sample(self, path_prob: np.ndarray) -> np.ndarray:
        """(X, Y) float32: ``path_prob: (H, W) float32`` at the visible cell centres, 0 elsewhere."""
        img = np.ascontiguousarray(path_prob, dtype=np.float32)
        if img.shape != tuple(self.image_hw):
            raise ValueError(f"path_prob: expected {self.image_hw}, got {img.shape}")
        X, Y = self.grid.shape
        if self.warp is not None:
            layer = cv2.warpPerspective(img, self.warp, (Y, X), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                                        borderMode=cv2.BORDER_REPLICATE)
        else:
            assert self.map_uv is not None  # no warp: the distorted camera's pixel map
            layer = cv2.remap(img, self.map_uv[..., 0], self.map_uv[..., 1], cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_REPLICATE)
        layer[~self.visible] = 0.0
        return layer

    def fill_near(self, layer: np.ndarray) -> None:
        """Copy, in place, each ``near`` cell's value from the nearest visible cell ahead of it."""
        layer[self.near] = layer.reshape(-1)[self.near_source]


def near_cells(visible: np.ndarray, grid: GridConfig, near_fill_m: float) -> tuple[np.ndarray, np.ndarray]:
    """``(near (X, Y) bool, near_source (n,) int64)`` of ``GroundProjection`` (x >= 0 only)."""
    X, Y = visible.shape
    near = np.zeros((X, Y), bool)
    src = np.zeros((X, Y), np.int64)
    if near_fill_m <= 0:
        return near, src[near]
    first = np.argmax(visible, axis=0)  # (Y,) first visible ix of each column
    has = np.asarray(visible.any(axis=0))
    ix = np.arange(X)[:, None]
    x, _ = grid.centres()
    reach = int(np.floor(near_fill_m / grid.cell_m + 1e-9))
    near = has[None, :] & (ix < first[None, :]) & (ix >= first[None, :] - reach) & (x[:, None] >= 0.0)
    src = first[None, :] * Y + np.arange(Y)[None, :] + np.zeros((X, 1), np.int64)
    return near, src[near]


def ground_projection(calibration: Calibration, grid: GridConfig, max_range_m: float = 30.0,
                      near_fill_m: float = 0.0) -> GroundProjection:
    """Precompute the cell-to-image geometry (a few ms; reuse it for every frame)."""
    uv, depth = cell_pixels(calibration, grid)
    visible = _visible(calibration, grid, max_range_m, uv, depth)
    near, source = near_cells(visible, grid, near_fill_m)
    idx = (uv - np.float32(PIXEL_CENTRE)).astype(np.float32)
    distorted = has_distortion(calibration)
    warp = None if distorted else _to_index(grid_to_image_matrix(calibration, grid))
    return GroundProjection((calibration.image_hw[0], calibration.image_hw[1]), grid, warp, idx if distorted else None, visible, near, source)


def visible_cells(calibration: Calibration, grid: GridConfig, max_range_m: float) -> np.ndarray:
    """(X, Y) bool: cells whose centre the camera sees on the ground within ``max_range_m``."""
    return ground_projection(calibration, grid, max_range_m).visible


def path_to_ground(
    path_prob: np.ndarray, calibration: Calibration, grid: GridConfig, max_range_m: float = 30.0
) -> tuple[np.ndarray, np.ndarray]:
    """Sample a path probability image ``(H, W) float32`` at the ground cells.

    Returns ``layer: (X, Y) float32`` (0 where not visible) and ``visible: (X, Y) bool``.
    For many frames keep a ``ground_projection`` and call its ``sample``.
    """
    proj = ground_projection(calibration, grid, max_range_m)
    return proj.sample(path_prob), proj.visible


def cast_obstacles(
    points_vehicle_m: np.ndarray, grid: GridConfig, min_z_m: float, max_z_m: float
) -> np.ndarray:
    """(X, Y) int32 count of laser points ``(M, 3)`` with ``min_z_m <= z <= max_z_m`` per cell."""
    pts = np.asarray(points_vehicle_m, dtype=np.float32).reshape(-1, 3)
    X, Y = grid.shape
    a = (pts[:, :2] - np.array([grid.x_min_m, grid.y_min_m], np.float32)) * np.float32(1.0 / grid.cell_m)
    z = pts[:, 2]
    ok = (z >= min_z_m) & (z <= max_z_m) & (a[:, 0] >= 0) & (a[:, 0] < X) & (a[:, 1] >= 0) & (a[:, 1] < Y)
    ai = a[ok].astype(np.int64)  # truncation is floor here: a >= 0
    return np.bincount(ai[:, 0] * Y + ai[:, 1], minlength=X * Y).reshape(X, Y).astype(np.int32)
