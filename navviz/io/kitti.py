"""``import_kitti``: a KITTI raw ``*_sync`` drive -> a session.

Layout read (the KITTI raw devkit's)::

    DATE/calib_cam_to_cam.txt     S_rect_02 (W H), R_rect_00 (3x3), P_rect_02 (3x4)
    DATE/calib_velo_to_cam.txt    R, T: Velodyne -> camera 0 (unrectified)
    DATE/calib_imu_to_velo.txt    R, T: IMU (OXTS) -> Velodyne
    DATE/DATE_drive_NNNN_sync/
      image_02/data/0000000000.png, image_02/timestamps.txt    rectified colour camera 2
      velodyne_points/data/0000000000.bin (N, 4) float32 x y z reflectance, .../timestamps.txt
      oxts/data/0000000000.txt (30 values: lat lon alt roll pitch yaw ...), oxts/timestamps.txt

Frames: vehicle = the OXTS/IMU frame (x forward, y left, z up) moved down to the ground, its
height from ``velodyne_height_m`` (1.73 m on the KITTI car) and the IMU -> Velodyne offset;
camera = rectified camera 2 (K = P_rect_02[:, :3], its baseline folded into T_vehicle_camera,
no distortion); world = local ENU at the first OXTS fix through pyproj. OXTS is RTK, so it is
the precise pose, and the low-cost GPS is made from it (``GpsNoise``, seeded, recorded).
Velodyne rings are derived from elevation (HDL-64E: 64 beams over +2 .. -24.9 deg).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

import cv2
import numpy as np
from tqdm import tqdm

from navviz.geometry import T_world_vehicle, invert_T, make_T
from navviz.io.errors import ImportInputError
from navviz.io.output import GpsNoise, ImportedStreams, MapSpec, finish_import, staged_folder
from navviz.io.timematch import first_unsorted, interp_xyz_yaw, median_rate_hz, transform_points_fast
from navviz.maps.geodesy import LocalFrame
from navviz.session import Calibration, LaserScan, SessionWriter
from navviz.session.manifest import ManifestError

KITTI_VELODYNE_HEIGHT_M = 1.73  # KITTI setup: the Velodyne's height above the ground
HDL64_ELEVATION_DEG = (2.0, -24.9)  # top and bottom beam of the HDL-64E
MAX_SCAN_OFFSET_S = 0.1


@dataclass(frozen=True)
class KittiOptions:
    """How to read one KITTI drive (the ``navviz import kitti`` flags)."""

    every: int = 1
    gps_noise: GpsNoise = field(default_factory=GpsNoise)
    velodyne_height_m: float = KITTI_VELODYNE_HEIGHT_M
    map_spec: MapSpec | None = None
    route_file: Path | None = None


@dataclass(frozen=True)
class KittiCalib:
    """The transforms and intrinsics of one KITTI date folder."""

    K: np.ndarray  # (3, 3) rectified camera 2
    image_hw: tuple[int, int]
    T_cam2_velo: np.ndarray  # (4, 4) Velodyne -> rectified camera 2
    T_velo_imu: np.ndarray  # (4, 4) IMU -> Velodyne


def read_calib_file(path: Path) -> dict[str, np.ndarray]:
    """``key: v1 v2 ...`` lines -> arrays (the non-numeric calib_time line is skipped)."""
    if not path.is_file():
        raise ImportInputError(path, "", "missing calibration file (KITTI raw keeps it in the date folder "
                               "beside the *_sync drive)")
    out = {}
    for n, line in enumerate(path.read_text().splitlines(), 1):
        key, sep, vals = line.partition(":")
        if not sep:
            continue
        try:
            out[key.strip()] = np.array([float(v) for v in vals.split()])
        except ValueError:
            if key.strip() != "calib_time":
                raise ImportInputError(path, f"line {n}", f"{key.strip()}: not numbers") from None
    return out


def _need(d: dict[str, np.ndarray], path: Path, key: str, size: int) -> np.ndarray:
    if key not in d:
        raise ImportInputError(path, key, "missing from the calibration file")
    if d[key].size != size or not np.all(np.isfinite(d[key])):
        raise ImportInputError(path, key, f"expected {size} finite numbers, got {d[key].size}")
    return d[key]


def read_kitti_calib(date_dir: Path) -> KittiCalib:
    """Camera 2 intrinsics and the Velodyne / IMU transforms from the date folder."""
    p_cc, p_vc, p_iv = (date_dir / f for f in ("calib_cam_to_cam.txt", "calib_velo_to_cam.txt",
                                               "calib_imu_to_velo.txt"))
    cc, vc, iv = read_calib_file(p_cc), read_calib_file(p_vc), read_calib_file(p_iv)
    P = _need(cc, p_cc, "P_rect_02", 12).reshape(3, 4)
    R_rect = make_T(_need(cc, p_cc, "R_rect_00", 9).reshape(3, 3), np.zeros(3))
    w, h = _need(cc, p_cc, "S_rect_02", 2)
    K = P[:, :3]
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise ImportInputError(p_cc, "P_rect_02", "not a pinhole projection (focal length <= 0)")
    T_rect2_rect0 = make_T(np.eye(3), np.linalg.solve(K, P[:, 3]))
    T_cam0_velo = make_T(_need(vc, p_vc, "R", 9).reshape(3, 3), _need(vc, p_vc, "T", 3))
    T_velo_imu = make_T(_need(iv, p_iv, "R", 9).reshape(3, 3), _need(iv, p_iv, "T", 3))
    return KittiCalib(K, (int(round(h)), int(round(w))), T_rect2_rect0 @ R_rect @ T_cam0_velo, T_velo_imu)


def read_timestamps(path: Path) -> np.ndarray:
    """KITTI ``YYYY-MM-DD HH:MM:SS.fffffffff`` lines -> ``(n,)`` float64 Unix seconds (UTC)."""
    if not path.is_file():
        raise ImportInputError(path, "", "missing timestamps file")
    out = []
    for n, line in enumerate(path.read_text().splitlines(), 1):
        if not line.strip():
            continue
        try:
            day, _, frac = line.strip().partition(".")
            base = datetime.strptime(day, "%Y-%m-%d %H:%M:%S").replace(tzinfo=UTC).timestamp()
            out.append(base + (float("0." + frac) if frac else 0.0))
        except ValueError:
            raise ImportInputError(path, f"line {n}", f"not a KITTI timestamp: {line.strip()!r}") from None
    t = np.array(out)
    bad = first_unsorted(t)
    if bad is not None:
        raise ImportInputError(path, f"line {bad + 1}", "timestamps go back in time (clock jump or unsorted)")
    return t


def read_oxts(drive: Path) -> tuple[np.ndarray, np.ndarray]:
    """``(n,)`` stamps and ``(n, 6)`` lat, lon, alt, roll, pitch, yaw of the OXTS packets."""
    t = read_timestamps(drive / "oxts" / "timestamps.txt")
    files = sorted((drive / "oxts" / "data").glob("*.txt"))
    if len(files) != len(t):
        raise ImportInputError(drive / "oxts" / "data", "", f"{len(files)} packets for {len(t)} timestamps")
    rows = []
    for f in files:
        try:
            v = np.array([float(x) for x in f.read_text().split()])
        except ValueError:
            raise ImportInputError(f, "", "an OXTS packet holds 30 numbers") from None
        if v.size < 6 or not np.all(np.isfinite(v[:6])):
            raise ImportInputError(f, "", f"an OXTS packet holds 30 finite numbers, got {v.size}")
        rows.append(v[:6])
    return t, np.array(rows)


def ring_from_elevation(points_m: np.ndarray, top_bottom_deg: tuple[float, float] = HDL64_ELEVATION_DEG,
                        beams: int = 64) -> np.ndarray:
    """``(M,) uint8`` beam index 0 (top) .. beams-1 from each point's elevation in the laser frame."""
    elev = np.degrees(np.arctan2(points_m[:, 2], np.hypot(points_m[:, 0], points_m[:, 1])))
    top, bottom = top_bottom_deg
    return np.clip(np.round((top - elev) / (top - bottom) * (beams - 1)), 0, beams - 1).astype(np.uint8)


def _files(folder: Path, pattern: str, expect: int | None = None) -> list[Path]:
    files = sorted(folder.glob(pattern))
    if not files:
        raise ImportInputError(folder, "", f"missing or empty ({pattern} expected; is this a KITTI *_sync drive?)")
    if expect is not None and len(files) != expect:
        raise ImportInputError(folder, "", f"{len(files)} files for {expect} timestamps")
    return files


def _mounts(calib: KittiCalib, opts: KittiOptions) -> tuple[np.ndarray, np.ndarray]:
    """(T_vehicle_velo, T_vehicle_camera): the vehicle origin on the ground under the IMU."""
    T_imu_velo = invert_T(calib.T_velo_imu)
    h_imu = opts.velodyne_height_m - T_imu_velo[2, 3]
    T_vehicle_velo = make_T(np.eye(3), np.array([0.0, 0.0, h_imu])) @ T_imu_velo
    return T_vehicle_velo, T_vehicle_velo @ invert_T(calib.T_cam2_velo)


def _read_scan(path: Path) -> np.ndarray:
    raw = np.fromfile(path, dtype="<f4")
    if raw.size % 4:
        raise ImportInputError(path, "", f"{raw.size * 4} bytes is not a whole number of (x, y, z, r) float32 points")
    pts = raw.reshape(-1, 4)
    return pts[np.isfinite(pts).all(1)]


def _read_image(path: Path, hw: tuple[int, int], calib_path: Path) -> np.ndarray:
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise ImportInputError(path, "", "missing or unreadable image")
    if img.shape[:2] != hw:
        raise ImportInputError(path, "", f"is {img.shape[1]}x{img.shape[0]}, S_rect_02 in {calib_path.name} says "
                               f"{hw[1]}x{hw[0]}")
    return np.ascontiguousarray(img[:, :, ::-1])


def import_kitti(drive: Path | str, out: Path | str, opts: KittiOptions = KittiOptions(), overwrite: bool = False,
                 progress: bool = False) -> int:
    """Import one KITTI raw drive folder into a session at ``out``; returns the frame count."""
    drive, out = Path(drive), Path(out)
    if not drive.is_dir():
        raise ImportInputError(drive, "", "not a folder (expected DATE/DATE_drive_NNNN_sync)")
    calib = read_kitti_calib(drive.parent)
    cam_t = read_timestamps(drive / "image_02" / "timestamps.txt")
    velo_t = read_timestamps(drive / "velodyne_points" / "timestamps.txt")
    images = _files(drive / "image_02" / "data", "*.png", len(cam_t))
    scans = _files(drive / "velodyne_points" / "data", "*.bin", len(velo_t))
    oxts_t, oxts = read_oxts(drive)
    frame = LocalFrame.from_origin(oxts[0, 0], oxts[0, 1])
    poses = np.c_[frame.to_enu(oxts[:, :2]), oxts[:, 2] - oxts[0, 2], oxts[:, 5]]
    T_vehicle_velo, T_vehicle_cam = _mounts(calib, opts)
    try:
        calibration = Calibration(calib.K, np.zeros(5), calib.image_hw, T_vehicle_cam, T_vehicle_velo)
    except ManifestError as exc:
        raise ImportInputError(drive.parent, "calibration", str(exc)) from None
    keep = [i for i in range(0, len(cam_t), opts.every) if oxts_t[0] <= cam_t[i] <= oxts_t[-1]]
    with staged_folder(out, overwrite) as tmp, SessionWriter(tmp) as wr:
        for i in tqdm(keep, desc="importing", unit="frame", disable=not progress):
            j = int(np.argmin(np.abs(velo_t - cam_t[i])))
            if abs(velo_t[j] - cam_t[i]) > MAX_SCAN_OFFSET_S:
                raise ImportInputError(scans[j], "", f"the scan nearest camera frame {i} is "
                                       f"{abs(velo_t[j] - cam_t[i]):.3f} s away (limit {MAX_SCAN_OFFSET_S} s)")
            pts = _read_scan(scans[j])
            p_cam, p_scan = interp_xyz_yaw(oxts_t, poses, [cam_t[i], velo_t[j]])
            T = invert_T(T_world_vehicle(*p_cam)) @ T_world_vehicle(*p_scan) @ T_vehicle_velo
            xyz = transform_points_fast(T, pts[:, :3])
            inten = np.clip(np.round(pts[:, 3] * 255.0), 0, 255).astype(np.uint8)
            scan = LaserScan(xyz, inten, ring_from_elevation(pts[:, :3]))
            wr.add_frame(float(cam_t[i]), _read_image(images[i], calib.image_hw, drive.parent), scan)
        if wr.frames == 0:
            raise ImportInputError(drive / "oxts", "", "no camera frame falls within the OXTS time span")
        gps_t, gps_enu = opts.gps_noise.fixes(oxts_t, poses[:, :2])
        params = {"dataset": "KITTI raw", "drive": drive.name, "camera": "image_02 (rectified, P_rect_02)",
                  "every": opts.every, "velodyne_height_m": opts.velodyne_height_m,
                  "ring": "derived from elevation (HDL-64E, 64 beams)", "pose_source": "oxts (RTK)",
                  "gps": {"made_from": "oxts", **opts.gps_noise.to_dict()}, "origin": "first oxts fix"}
        rates = {"camera": median_rate_hz(wr.stamps_s), "laser": median_rate_hz(velo_t), "pose": median_rate_hz(oxts_t),
                 "gps": opts.gps_noise.rate_hz}
        streams = ImportedStreams(frame, calibration, oxts_t, poses, gps_t, frame.to_lat_lon(gps_enu), rates, params)
        finish_import(wr, out.name, "navviz.io.kitti", drive, streams, opts.map_spec, opts.route_file)
        return wr.frames
