"""Small scenes for the cost-map tests: a simulator-like camera, path images, laser walls."""

from __future__ import annotations

import numpy as np

from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, make_T
from navviz.labels import footprint_mask
from navviz.session import Calibration, LaserScan


def camera(h: int = 160, w: int = 320, pitch_down_rad: float = 0.06, dist: np.ndarray | None = None) -> Calibration:
    """A forward camera 1.6 m up, 1.5 m ahead of the rear axle, ~85 degrees wide."""
    f = 0.55 * w
    K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
    c, s = np.cos(pitch_down_rad), np.sin(pitch_down_rad)
    R_pitch = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    T_cam = make_T(R_pitch @ R_VEHICLE_CAMERA_NOMINAL, np.array([1.5, 0.0, 1.6]))
    return Calibration(K, np.zeros(5) if dist is None else dist, (h, w), T_cam,
                       make_T(np.eye(3), np.array([1.0, 0.0, 1.9])))


def path_image(centre_xy_m: np.ndarray, cal: Calibration, width_m: float = 2.0) -> np.ndarray:
    """(H, W) float32 path probability: 1 on the band swept along ``centre_xy_m``."""
    return footprint_mask(centre_xy_m, width_m, cal, 30.0).astype(np.float32)


def straight(length_m: float = 30.0, y_m: float = 0.0) -> np.ndarray:
    """(n, 2) straight centre line along +x at lateral offset ``y_m``."""
    x = np.arange(0.0, length_m + 1e-9, 0.2)
    return np.stack([x, np.full_like(x, y_m)], 1)


def scan(points_m: np.ndarray) -> LaserScan:
    pts = np.asarray(points_m, np.float32).reshape(-1, 3)
    return LaserScan(pts, np.zeros(len(pts), np.uint8), np.zeros(len(pts), np.uint8))


def wall(x_m: float, y0_m: float, y1_m: float, z0_m: float = 0.3, z1_m: float = 1.5) -> np.ndarray:
    """(M, 3) points on a wall at x = x_m across y0..y1, heights z0..z1."""
    y, z = np.meshgrid(np.arange(y0_m, y1_m + 1e-9, 0.1), np.arange(z0_m, z1_m + 1e-9, 0.2))
    return np.stack([np.full(y.size, x_m), y.ravel(), z.ravel()], 1).astype(np.float32)
