"""Write a navviz session as a KITTI raw drive folder (the devkit's layout and file formats).

The mounts are chosen so that the KITTI frames reproduce the session's: the IMU sits on the
rear axle ``IMU_HEIGHT_M`` up, the Velodyne at the session's laser mount, camera 2 rectified with
a baseline and a small R_rect_00 so every KITTI transform is exercised.
"""

from __future__ import annotations

from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np

from navviz.geometry import invert_T, make_T, rot_z
from navviz.maps.geodesy import LocalFrame
from navviz.session import Session

IMU_HEIGHT_M = 0.93
BASELINE_M = np.array([0.06, 0.0, 0.0])
R_RECT = rot_z(0.004)


def _stamp(t: float) -> str:
    sec = int(np.floor(t))
    return datetime.fromtimestamp(sec, UTC).strftime("%Y-%m-%d %H:%M:%S") + f".{int(round((t - sec) * 1e9)):09d}"


def _fmt(a: np.ndarray) -> str:
    return " ".join(f"{v:.12e}" for v in np.ravel(a))


def write_kitti(session_folder: Path, root: Path, skip: str | None = None) -> tuple[Path, float]:
    """``root/2011_09_26/2011_09_26_drive_0001_sync`` from a session; returns it and the Velodyne height."""
    s = Session.open(session_folder)
    cal = s.manifest.calibration
    date = root / "2011_09_26"
    drive = date / "2011_09_26_drive_0001_sync"
    T_vehicle_imu = make_T(np.eye(3), np.array([0.0, 0.0, IMU_HEIGHT_M]))
    T_velo_imu = invert_T(cal.T_vehicle_laser) @ T_vehicle_imu
    T_cam2_velo = invert_T(cal.T_vehicle_camera) @ cal.T_vehicle_laser
    # T_cam2_velo = [I | t] @ R_rect @ T_cam0_velo  ->  T_cam0_velo
    T_cam0_velo = invert_T(make_T(R_RECT, np.zeros(3))) @ make_T(np.eye(3), -BASELINE_M) @ T_cam2_velo
    P = cal.K @ np.c_[np.eye(3), BASELINE_M]
    h, w = cal.image_hw
    date.mkdir(parents=True)
    if skip != "calib_cam_to_cam":
        (date / "calib_cam_to_cam.txt").write_text(
            "calib_time: 09-Jan-2012 13:57:47\ncorner_dist: 9.950000e-02\n"
            f"S_rect_02: {w:.6e} {h:.6e}\nR_rect_00: {_fmt(R_RECT)}\nP_rect_02: {_fmt(P)}\n")
    (date / "calib_velo_to_cam.txt").write_text(
        f"calib_time: 15-Mar-2012 11:37:16\nR: {_fmt(T_cam0_velo[:3, :3])}\nT: {_fmt(T_cam0_velo[:3, 3])}\n")
    (date / "calib_imu_to_velo.txt").write_text(
        f"calib_time: 25-May-2012 16:47:16\nR: {_fmt(T_velo_imu[:3, :3])}\nT: {_fmt(T_velo_imu[:3, 3])}\n")
    for sub in ("image_02/data", "velodyne_points/data", "oxts/data"):
        (drive / sub).mkdir(parents=True)
    stamps = "\n".join(_stamp(float(t)) for t in s.frame_stamp_s) + "\n"
    for sub in ("image_02", "velodyne_points", "oxts"):
        (drive / sub / "timestamps.txt").write_text(stamps)
    frame = LocalFrame(*s.manifest.georef.origin_lat_lon)
    poses = s.pose_at_frames()
    ll = frame.to_lat_lon(poses[:, :2])
    T_laser_vehicle = invert_T(cal.T_vehicle_laser)
    for i in range(s.num_frames):
        cv2.imwrite(str(drive / "image_02/data" / f"{i:010d}.png"), s.image(i)[:, :, ::-1])
        sc = s.laser(i)
        pts = sc.points_vehicle_m.astype(np.float64) @ T_laser_vehicle[:3, :3].T + T_laser_vehicle[:3, 3]
        np.c_[pts, sc.intensity / 255.0].astype("<f4").tofile(drive / "velodyne_points/data" / f"{i:010d}.bin")
        oxts = np.zeros(30)
        oxts[:6] = [ll[i, 0], ll[i, 1], 100.0 + poses[i, 2], 0.0, 0.0, poses[i, 3]]
        oxts[23:] = [0.02, 0.02, 4, 10, 4, 4, 4]
        (drive / "oxts/data" / f"{i:010d}.txt").write_text(" ".join(f"{v:.15g}" for v in oxts) + "\n")
    velo_height = float(cal.T_vehicle_laser[2, 3])
    return drive, velo_height
