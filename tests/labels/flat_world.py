"""A tiny flat world for the label tests: known trajectory, hand-placed laser obstacles."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, make_T
from navviz.session import Calibration, DrawnRoute, Georef, HeadingLabel, LaserScan, Provenance, SessionWriter


def flat_calibration(h: int = 120, w: int = 240, pitch_down_rad: float = 0.08) -> Calibration:
    """A forward camera 1.5 m up, 1.0 m ahead of the rear axle, pitched slightly down."""
    f = 0.9 * w
    K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
    c, s = np.cos(pitch_down_rad), np.sin(pitch_down_rad)
    R_pitch = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])  # about vehicle y: tilts forward axis down
    T_cam = make_T(R_pitch @ R_VEHICLE_CAMERA_NOMINAL, np.array([1.0, 0.0, 1.5]))
    return Calibration(K, np.zeros(5), (h, w), T_cam, make_T(np.eye(3), np.array([0.5, 0.0, 1.8])))


def wall_points(x_m: float, y0_m: float, y1_m: float, z0_m: float = 0.0, z1_m: float = 1.5,
                step_m: float = 0.05) -> np.ndarray:
    """(M, 3) float32 laser-like points on a vertical wall at x = x_m from y0 to y1."""
    y, z = np.meshgrid(np.arange(y0_m, y1_m, step_m), np.arange(z0_m, z1_m, step_m))
    return np.stack([np.full(y.size, x_m), y.ravel(), z.ravel()], 1).astype(np.float32)


def write_flat_world(folder: Path, poses_xyz_yaw: np.ndarray, scans: list[np.ndarray],
                     calibration: Calibration | None = None) -> Path:
    """A session on flat ground: one frame per pose at 10 Hz, grey images, the given scans
    (vehicle frame) per frame, truth classes all ROAD."""
    cal = calibration or flat_calibration()
    h, w = cal.image_hw
    n = len(poses_xyz_yaw)
    stamps = 10.0 + 0.1 * np.arange(n)
    with SessionWriter(folder) as wr:
        for i in range(n):
            pts = scans[min(i, len(scans) - 1)].astype(np.float32)
            scan = LaserScan(pts, np.zeros(len(pts), np.uint8), np.zeros(len(pts), np.uint8))
            wr.add_frame(float(stamps[i]), np.full((h, w, 3), 128, np.uint8), scan,
                         truth_classes=np.ones((h, w), np.uint8), truth_route_s_m=float(i))
        A = np.array([[0.5, 0, -50.0], [0, -0.5, 50.0]])
        wr.finish(
            name=folder.name, provenance=Provenance("simulator", "tests.labels", {}), calibration=cal,
            georef=Georef(A, (30.0, 120.0)), rates_hz={"camera": 10.0, "laser": 10.0, "gps": 10.0, "pose": 10.0},
            pose_stamp_s=stamps, poses_xyz_yaw=poses_xyz_yaw, gps_stamp_s=stamps,
            gps_lat_lon=np.tile([30.0, 120.0], (n, 1)), gps_enu_m=poses_xyz_yaw[:, :2],
            map_rgb=np.full((200, 200, 3), 230, np.uint8),
            route=DrawnRoute(np.array([[100.0, 100.0], [150.0, 100.0]]), (HeadingLabel(0, 1, 0.0),)),
        )
    return folder


def straight_poses(n: int = 120, speed_mps: float = 4.0, yaw: float = 0.3) -> np.ndarray:
    """(n, 4) poses driving straight along world heading ``yaw`` at ``speed_mps`` (10 Hz)."""
    s = speed_mps * 0.1 * np.arange(n)
    return np.stack([5.0 + s * np.cos(yaw), -3.0 + s * np.sin(yaw), np.zeros(n), np.full(n, yaw)], 1)
