"""Shared test factories: tiny synthetic drives written with the real session writer,
and ``require_tool`` (skip locally, fail under CI=true). Import as ``from factories import ...``
(a plain module, so it never collides with the per-folder conftest.py files)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from navviz.geometry import R_VEHICLE_CAMERA_NOMINAL, make_T
from navviz.session import Calibration, DrawnRoute, Georef, HeadingLabel, LaserScan, Provenance, SessionWriter

IN_CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require_tool(path: str) -> str:
    """Return ``path`` if the executable exists; skip locally, fail under CI=true."""
    if shutil.which(path) or Path(path).is_file():
        return path
    if IN_CI:
        pytest.fail(f"{path} is required under CI (install it in .ci/run)")
    pytest.skip(f"{path} not installed")


def tiny_calibration(h: int = 64, w: int = 96) -> Calibration:
    """A forward camera 1.5 m up, 1.0 m ahead of the rear axle; laser at 1.8 m."""
    f = 0.8 * w
    K = np.array([[f, 0, w / 2], [0, f, h / 2], [0, 0, 1.0]])
    T_cam = make_T(R_VEHICLE_CAMERA_NOMINAL, np.array([1.0, 0.0, 1.5]))
    T_laser = make_T(np.eye(3), np.array([0.5, 0.0, 1.8]))
    return Calibration(K, np.zeros(5), (h, w), T_cam, T_laser)


def write_tiny_session(folder: Path, frames: int = 20, h: int = 64, w: int = 96, seed: int = 0,
                       map_rgb: np.ndarray | None = None, extra_points_vehicle_m: np.ndarray | None = None) -> Path:
    """A straight drive east at 5 m/s with random images and laser points, GPS at 2 Hz.
    ``map_rgb``: an (80, 160, 3) uint8 map instead of the plain grey one (0.5 m/px, x -20..60 m,
    y 20..-20 m); ``extra_points_vehicle_m``: (n, 3) returns added to every scan."""
    rng = np.random.default_rng(seed)
    dt = 0.1
    stamps = 100.0 + dt * np.arange(frames)
    with SessionWriter(folder) as wr:
        for i in range(frames):
            img = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
            n = int(rng.integers(50, 100))
            pts = rng.normal(0, 5, (n, 3)).astype(np.float32)
            if extra_points_vehicle_m is not None:
                pts = np.concatenate([pts, np.asarray(extra_points_vehicle_m, np.float32)])
                n = len(pts)
            scan = LaserScan(pts, rng.integers(0, 255, n, dtype=np.uint8), rng.integers(0, 16, n, dtype=np.uint8))
            classes = np.full((h, w), 1, np.uint8)
            wr.add_frame(float(stamps[i]), img, scan, truth_classes=classes, truth_route_s_m=5.0 * dt * i)
        poses = np.stack([5.0 * dt * np.arange(frames), np.zeros(frames), np.zeros(frames), np.zeros(frames)], 1)
        gps_t = stamps[::5]
        gps_enu = poses[::5, :2] + rng.normal(0, 1.0, (len(gps_t), 2))
        lat_lon = np.stack([30.0 + gps_enu[:, 1] / 111_000.0, 120.0 + gps_enu[:, 0] / 96_000.0], 1)
        res = 0.5
        A = np.array([[res, 0, -20.0], [0, -res, 20.0]])
        map_rgb = np.full((80, 160, 3), 230, np.uint8) if map_rgb is None else map_rgb
        route = DrawnRoute(np.array([[40.0, 40.0], [80.0, 40.0], [120.0, 40.0]]), (HeadingLabel(0, 2, 0.0),))
        wr.finish(
            name=folder.name, provenance=Provenance("simulator", "tests.conftest", {"seed": seed}),
            calibration=tiny_calibration(h, w), georef=Georef(A, (30.0, 120.0)),
            rates_hz={"camera": 10.0, "laser": 10.0, "gps": 2.0, "pose": 10.0},
            pose_stamp_s=stamps, poses_xyz_yaw=poses, gps_stamp_s=gps_t, gps_lat_lon=lat_lon,
            gps_enu_m=gps_enu, map_rgb=map_rgb, route=route,
        )
    return folder
