"""Rigid transforms and small geometry helpers shared by every stage.

Conventions (DESIGN.md): world ENU metres; vehicle x forward, y left, z up; camera OpenCV
(x right, y down, z forward). ``T_a_b`` maps points from frame b into frame a.
"""

from __future__ import annotations

from typing import overload

import numpy as np

# Rotation taking camera-frame vectors (x right, y down, z forward) into the vehicle frame.
R_VEHICLE_CAMERA_NOMINAL = np.array(
    [[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]], dtype=np.float64
)


@overload
def wrap_angle(a: float) -> float: ...
@overload
def wrap_angle(a: np.ndarray) -> np.ndarray: ...
def wrap_angle(a: np.ndarray | float) -> np.ndarray | float:
    """Wrap radians to [-pi, pi) (a float for a float: numpy's float64 is one)."""
    return (np.asarray(a) + np.pi) % (2.0 * np.pi) - np.pi


def rot_z(yaw: float) -> np.ndarray:
    """(3, 3) rotation about z by ``yaw`` radians (counter-clockwise)."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rot_y(pitch: float) -> np.ndarray:
    """(3, 3) rotation about y by ``pitch`` radians."""
    c, s = np.cos(pitch), np.sin(pitch)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def make_T(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """(4, 4) homogeneous transform from rotation (3, 3) and translation (3,)."""
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def invert_T(T: np.ndarray) -> np.ndarray:
    """Inverse of a rigid (4, 4) transform."""
    R, t = T[:3, :3], T[:3, 3]
    return make_T(R.T, -R.T @ t)


def transform_points(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Apply (4, 4) ``T`` to ``points: (N, 3)``; returns (N, 3) in the input dtype."""
    out = points @ T[:3, :3].T.astype(points.dtype) + T[:3, 3].astype(points.dtype)
    return out


def T_world_vehicle(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """(4, 4) pose of the vehicle in the world from a planar pose (metres, radians)."""
    return make_T(rot_z(yaw), np.array([x, y, z], dtype=np.float64))


def world_to_vehicle_2d(xy_world: np.ndarray, pose_xyyaw: np.ndarray) -> np.ndarray:
    """World points (N, 2) into the vehicle frame of planar pose (x, y, yaw): (N, 2)."""
    x, y, yaw = pose_xyyaw[0], pose_xyyaw[1], pose_xyyaw[2]
    d = np.asarray(xy_world, dtype=np.float64) - np.array([x, y])
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)


def project_points(K: np.ndarray, points_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pinhole projection of (N, 3) camera-frame points: (N, 2) pixels and (N,) in-front mask."""
    z = points_camera[:, 2]
    front = z > 1e-6
    zs = np.where(front, z, 1.0)
    u = K[0, 0] * points_camera[:, 0] / zs + K[0, 2]
    v = K[1, 1] * points_camera[:, 1] / zs + K[1, 2]
    return np.stack([u, v], axis=1), front


def pixels_to_ground(
    uv: np.ndarray, K: np.ndarray, T_vehicle_camera: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Back-project pixels (N, 2) onto the flat ground z = 0 of the vehicle frame.

    Returns (N, 2) vehicle-frame x, y metres and an (N,) mask of rays that hit the ground
    in front of the camera (pixels at or above the horizon do not).
    """
    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    rays_cam = np.stack([(uv[:, 0] - K[0, 2]) / K[0, 0], (uv[:, 1] - K[1, 2]) / K[1, 1], np.ones(len(uv))], 1)
    R, c = T_vehicle_camera[:3, :3], T_vehicle_camera[:3, 3]
    rays = rays_cam @ R.T
    hit = rays[:, 2] < -1e-9
    t = np.where(hit, -c[2] / np.where(hit, rays[:, 2], -1.0), 0.0)
    xy = c[:2] + rays[:, :2] * t[:, None]
    return xy, hit
