"""Flat-ground camera geometry shared by the labels and the cost map.

Conventions (DESIGN.md): vehicle frame x forward, y left, z up, the ground is z = 0;
camera OpenCV (x right, y down, z forward). Pixels: the continuous image coordinates of
``K`` (what ``cv2.projectPoints`` returns) put the *corner* of pixel (row 0, col 0) at
(0, 0), so pixel (v, u) covers [u, u + 1) x [v, v + 1) and its centre is at
(u + 0.5, v + 0.5) (``PIXEL_CENTRE``): the convention the simulator renders with and
``navviz.evaluate`` reads. A point at ``uv`` falls in pixel ``floor(uv)``. Distortion (``calibration.dist``) is honoured
everywhere: forward projection through ``cv2.projectPoints``, back-projection through
``cv2.undistortPoints``.
"""

from __future__ import annotations

import cv2
import numpy as np

from navviz.geometry import invert_T
from navviz.session import Calibration, LaserScan

MIN_DEPTH_M = 0.1  # points nearer than this to the camera plane are not projected
PIXEL_CENTRE = 0.5  # continuous coordinate of a pixel's centre, relative to its index


def has_distortion(calibration: Calibration) -> bool:
    """True when the calibration has any non-zero distortion coefficient."""
    return bool(np.any(calibration.dist != 0.0))


def ground_to_image_homography(calibration: Calibration) -> np.ndarray:
    """(3, 3) H with [u, v, 1]^T ~ H @ [x, y, 1]^T for vehicle ground points (z = 0).

    Exact for the undistorted pinhole model: the camera maps the plane z = 0 by
    K @ [r1 r2 t] of T_camera_vehicle. The third row gives the point's camera depth.
    """
    T_cv = invert_T(calibration.T_vehicle_camera)
    return calibration.K @ np.stack([T_cv[:3, 0], T_cv[:3, 1], T_cv[:3, 3]], axis=1)


def project_vehicle_points(
    points_vehicle_m: np.ndarray, calibration: Calibration
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project (M, 3) vehicle-frame points into the image.

    Returns ``uv: (M, 2) float32`` pixels, ``depth: (M,) float32`` camera z in metres and
    ``valid: (M,) bool`` (in front of the camera and inside the image; pixel ``floor(uv)``).
    """
    pts = np.asarray(points_vehicle_m, dtype=np.float64).reshape(-1, 3)
    T_cv = invert_T(calibration.T_vehicle_camera)
    cam = pts @ T_cv[:3, :3].T + T_cv[:3, 3]
    depth = cam[:, 2]
    front = depth > MIN_DEPTH_M
    uv = np.full((len(pts), 2), -1.0, dtype=np.float64)
    if np.any(front):
        proj, _ = cv2.projectPoints(cam[front].reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                                    calibration.K, calibration.dist)
        uv[front] = proj.reshape(-1, 2)
    h, w = calibration.image_hw
    inside = (uv[:, 0] >= 0) & (uv[:, 0] < w) & (uv[:, 1] >= 0) & (uv[:, 1] < h)
    return uv.astype(np.float32), depth.astype(np.float32), front & inside


def project_laser(scan: LaserScan, calibration: Calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Project a laser scan (vehicle frame) into the image: ``(uv (M, 2), depth (M,), valid (M,))``."""
    return project_vehicle_points(scan.points_vehicle_m, calibration)


_GROUND_CACHE: dict[tuple, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
_GROUND_CACHE_SIZE = 4  # cameras; each entry is ~2.5 MB at 314 x 648


def pixel_ground_xy(calibration: Calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where every pixel centre's ray meets the flat ground.

    Returns ``ground_xy_m: (H, W, 2) float32`` vehicle x, y, ``depth_m: (H, W) float32``
    (camera z of the ground point) and ``hit: (H, W) bool`` (the ray goes down and meets
    the ground in front of the camera; pixels at or above the horizon do not). The arrays
    are read-only and shared: a pure function of the camera, computed once per calibration
    (it costs a few hundred ms at 314 x 648, and the evaluation's geometric baseline asks
    for it every frame and condition).
    """
    key = (tuple(calibration.image_hw), np.asarray(calibration.K).tobytes(), np.asarray(calibration.dist).tobytes(),
           np.asarray(calibration.T_vehicle_camera).tobytes())
    got = _GROUND_CACHE.get(key)
    if got is None:
        got = _pixel_ground_xy(calibration)
        for a in got:
            a.flags.writeable = False
        if len(_GROUND_CACHE) >= _GROUND_CACHE_SIZE:
            _GROUND_CACHE.pop(next(iter(_GROUND_CACHE)))
        _GROUND_CACHE[key] = got
    return got


def _pixel_ground_xy(calibration: Calibration) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``pixel_ground_xy`` computed afresh."""
    h, w = calibration.image_hw
    vv, uu = np.mgrid[0:h, 0:w]
    uv = np.stack([uu.ravel(), vv.ravel()], axis=1).astype(np.float64) + PIXEL_CENTRE
    if has_distortion(calibration):
        norm = cv2.undistortPoints(uv.reshape(-1, 1, 2), calibration.K, calibration.dist).reshape(-1, 2)
    else:
        K = calibration.K
        norm = np.stack([(uv[:, 0] - K[0, 2]) / K[0, 0], (uv[:, 1] - K[1, 2]) / K[1, 1]], axis=1)
    rays_cam = np.concatenate([norm, np.ones((len(norm), 1))], axis=1)
    R, c = calibration.T_vehicle_camera[:3, :3], calibration.T_vehicle_camera[:3, 3]
    rays = rays_cam @ R.T
    hit = rays[:, 2] < -1e-9
    t = np.where(hit, -c[2] / np.where(hit, rays[:, 2], -1.0), 0.0)
    xy = c[:2] + rays[:, :2] * t[:, None]
    depth = t  # rays_cam has z = 1, so the ray parameter is the camera depth
    return (xy.reshape(h, w, 2).astype(np.float32), depth.reshape(h, w).astype(np.float32),
            hit.reshape(h, w))
