"""Sensor models of the simulated vehicle: pinhole camera and VLP-16-like laser.

Both are described by their calibration (what goes in the session manifest) plus the unit
ray directions the ray caster shoots, in the sensor's own frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, make_T
from navviz.session import Calibration


def rot_x(a: float) -> np.ndarray:
    """(3, 3) rotation about x by ``a`` radians."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


@dataclass(frozen=True)
class CameraModel:
    """Pinhole camera: ``K (3, 3)``, ``image_hw``, ``T_vehicle_camera (4, 4)`` and
    ``rays_camera (H, W, 3) float64`` unit directions through each pixel centre (OpenCV axes)."""

    K: np.ndarray
    image_hw: tuple[int, int]
    T_vehicle_camera: np.ndarray
    rays_camera: np.ndarray


@dataclass(frozen=True)
class LaserModel:
    """Spinning laser: ``T_vehicle_laser (4, 4)``, ring elevations (R,) and azimuths (A,)
    radians, ``rays_laser (A, R, 3)`` unit directions, ``max_range_m``, ``range_noise_m``."""

    T_vehicle_laser: np.ndarray
    elevation_rad: np.ndarray
    azimuth_rad: np.ndarray
    rays_laser: np.ndarray
    max_range_m: float
    range_noise_m: float


def make_camera(image_hw: tuple[int, int], focal_px: float, forward_m: float, height_m: float, pitch_down_rad: float) -> CameraModel:
    """Camera looking forward, ``pitch_down_rad`` below horizontal, principal point at the centre."""
    h, w = image_hw
    K = np.array([[focal_px, 0, w / 2], [0, focal_px, h / 2], [0, 0, 1.0]])
    R = R_VEHICLE_CAMERA_NOMINAL @ rot_x(-pitch_down_rad)
    T = make_T(R, np.array([forward_m, 0.0, height_m]))
    u, v = np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5)
    rays = np.stack([(u - K[0, 2]) / focal_px, (v - K[1, 2]) / focal_px, np.ones_like(u)], -1)
    return CameraModel(K, (h, w), T, rays / np.linalg.norm(rays, axis=-1, keepdims=True))


def make_laser(rings: int, azimuth_steps: int, forward_m: float, height_m: float, max_range_m: float, range_noise_m: float) -> LaserModel:
    """Laser with ``rings`` rings over -15..+15 degrees and ``azimuth_steps`` columns per turn."""
    el = np.radians(np.linspace(-15.0, 15.0, rings))
    az = -np.pi + 2 * np.pi * (np.arange(azimuth_steps) + 0.5) / azimuth_steps
    ce, se = np.cos(el)[None, :], np.sin(el)[None, :]
    rays = np.stack([np.cos(az)[:, None] * ce, np.sin(az)[:, None] * ce, np.broadcast_to(se, (azimuth_steps, rings))], -1)
    T = make_T(np.eye(3), np.array([forward_m, 0.0, height_m]))
    return LaserModel(T, el, az, rays, max_range_m, range_noise_m)


def calibration(camera: CameraModel, laser: LaserModel) -> Calibration:
    """The session calibration of these sensors (no lens distortion)."""
    return Calibration(camera.K, np.zeros(5), camera.image_hw, camera.T_vehicle_camera, laser.T_vehicle_laser)
