"""The one session writer: streams frames to disk, writes the manifest last.

Usage::

    with SessionWriter(folder, name="demo") as w:
        for ...: w.add_frame(stamp_s, image_rgb, scan, truth_classes=...)
        w.finish(manifest_fields..., poses..., gps..., map_rgb, route)

A folder without ``manifest.json`` is an unfinished session and does not open.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path
from typing import BinaryIO

import cv2
import numpy as np
import numpy.typing as npt

from navviz.errors import SessionError
from navviz.session import layout as L
from navviz.session.layout import DrawnRoute, LaserScan
from navviz.session.manifest import Calibration, Counts, Georef, Manifest, Provenance

_NPY_HEADER_LEN = 128


def npy_header(dtype: np.dtype, shape: tuple[int, ...]) -> bytes:
    """A fixed-length (128 byte) .npy v1 header, so data can be streamed before the shape is known."""
    d = {"descr": np.lib.format.dtype_to_descr(np.dtype(dtype)), "fortran_order": False, "shape": shape}
    body = repr(d).encode("latin1")
    pad = _NPY_HEADER_LEN - 10 - len(body) - 1
    if pad < 0:
        raise ValueError(f"npy header too long for shape {shape}")
    body = body + b" " * pad + b"\n"
    return b"\x93NUMPY\x01\x00" + len(body).to_bytes(2, "little") + body


def atomic_write_bytes(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` via a temporary file and ``os.replace`` (all or nothing)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def save_npy(path: Path, arr: np.ndarray) -> None:
    """Save one array atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp.npy")
    np.save(tmp, arr)
    os.replace(tmp, path)


class _StreamedArray:
    """Rows appended to a .npy file whose header is rewritten with the final shape."""

    def __init__(self, path: Path, dtype: npt.DTypeLike, row_shape: tuple[int, ...]) -> None:
        self.path, self.dtype, self.row_shape, self.rows = path, np.dtype(dtype), row_shape, 0
        path.parent.mkdir(parents=True, exist_ok=True)
        self._f: BinaryIO = open(path, "wb")
        self._f.write(npy_header(self.dtype, (0, *row_shape)))

    def append(self, rows: np.ndarray) -> None:
        rows = np.ascontiguousarray(rows, dtype=self.dtype)
        if rows.shape[1:] != self.row_shape:
            raise ValueError(f"{self.path}: expected rows of shape {self.row_shape}, got {rows.shape[1:]}")
        if rows.size:
            self._f.write(rows.data.cast("B"))  # no copy of the rows
        self.rows += len(rows)

    def close(self) -> None:
        self._f.seek(0)
        self._f.write(npy_header(self.dtype, (self.rows, *self.row_shape)))
        self._f.close()


class SessionWriter:
    """Writes one session folder; frames stream in, everything else comes at ``finish``."""

    def __init__(self, folder: Path | str, overwrite: bool = False, jpeg_quality: int = 90) -> None:
        self.folder = Path(folder)
        if (self.folder / L.MANIFEST).exists() and not overwrite:
            raise SessionError(self.folder, "a session already exists here (pass overwrite to replace it)")
        if self.folder.exists() and overwrite:
            shutil.rmtree(self.folder)
        (self.folder / L.CAMERA_DIR).mkdir(parents=True, exist_ok=True)
        self.jpeg_quality = jpeg_quality
        self._stamps: list[float] = []
        self._offsets: list[int] = [0]
        self._points = _StreamedArray(self.folder / L.LASER_POINTS, np.float32, (3,))
        self._intensity = _StreamedArray(self.folder / L.LASER_INTENSITY, np.uint8, ())
        self._ring = _StreamedArray(self.folder / L.LASER_RING, np.uint8, ())
        self._truth_s: list[float] = []
        self._image_hw: tuple[int, int] | None = None

    def __enter__(self) -> SessionWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        for s in (self._points, self._intensity, self._ring):
            if not s._f.closed:
                s.close()

    @property
    def frames(self) -> int:
        return len(self._stamps)

    @property
    def stamps_s(self) -> np.ndarray:
        """(frames,) float64 stamps of the frames added so far."""
        return np.asarray(self._stamps, dtype=np.float64)

    def add_frame(
        self,
        stamp_s: float,
        image_rgb: np.ndarray,
        scan: LaserScan,
        truth_classes: np.ndarray | None = None,
        truth_route_s_m: float | None = None,
    ) -> None:
        """Append frame ``self.frames``: image (H, W, 3) uint8 RGB, its laser scan, optional truth."""
        if image_rgb.dtype != np.uint8 or image_rgb.ndim != 3 or image_rgb.shape[2] != 3:
            raise ValueError(f"image: expected (H, W, 3) uint8, got {image_rgb.shape} {image_rgb.dtype}")
        self._check_frame(stamp_s, image_rgb.shape[:2])
        ok, buf = cv2.imencode(".jpg", image_rgb[:, :, ::-1], [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if not ok:
            raise ValueError("image: JPEG encoding failed")
        self._append(stamp_s, buf.tobytes(), scan, truth_classes, truth_route_s_m)

    def add_frame_jpeg(self, stamp_s: float, jpeg: bytes, image_hw: tuple[int, int], scan: LaserScan) -> None:
        """Append a frame whose image is already a JPEG of ``image_hw`` (an importer's camera
        stream): stored as it is, no decode and re-encode."""
        if len(jpeg) < 4 or jpeg[:2] != b"\xff\xd8" or jpeg[-2:] != b"\xff\xd9":
            raise ValueError("image: not a complete JPEG")
        self._check_frame(stamp_s, (image_hw[0], image_hw[1]))
        self._append(stamp_s, jpeg, scan, None, None)

    def _check_frame(self, stamp_s: float, image_hw: tuple[int, int]) -> None:
        if self._image_hw is None:
            self._image_hw = image_hw
        elif image_hw != self._image_hw:
            raise ValueError(f"image: size {image_hw} differs from earlier frames {self._image_hw}")
        if self._stamps and stamp_s <= self._stamps[-1]:
            raise ValueError(f"stamp_s {stamp_s} is not after the previous frame's {self._stamps[-1]}")

    def _append(self, stamp_s: float, jpeg: bytes, scan: LaserScan, truth_classes: np.ndarray | None,
                truth_route_s_m: float | None) -> None:
        i = self.frames
        (self.folder / L.CAMERA_IMAGE.format(index=i)).write_bytes(jpeg)
        self._points.append(scan.points_vehicle_m.reshape(-1, 3))
        self._intensity.append(scan.intensity.reshape(-1))
        self._ring.append(scan.ring.reshape(-1))
        self._offsets.append(self._offsets[-1] + len(scan.points_vehicle_m))
        if truth_classes is not None:
            p = self.folder / L.TRUTH_CLASSES.format(index=i)
            p.parent.mkdir(parents=True, exist_ok=True)
            cv2.imwrite(str(p), truth_classes.astype(np.uint8))
        if truth_route_s_m is not None:
            self._truth_s.append(float(truth_route_s_m))
        self._stamps.append(float(stamp_s))

    def finish(
        self,
        name: str,
        provenance: Provenance,
        calibration: Calibration,
        georef: Georef,
        rates_hz: dict[str, float],
        pose_stamp_s: np.ndarray,
        poses_xyz_yaw: np.ndarray,
        gps_stamp_s: np.ndarray,
        gps_lat_lon: np.ndarray,
        gps_enu_m: np.ndarray,
        map_rgb: np.ndarray,
        route: DrawnRoute,
    ) -> Manifest:
        """Write the non-frame streams and, last, the manifest; returns it."""
        for s in (self._points, self._intensity, self._ring):
            s.close()
        f = self.folder
        save_npy(f / L.FRAME_STAMPS, np.asarray(self._stamps, dtype=np.float64))
        save_npy(f / L.LASER_OFFSETS, np.asarray(self._offsets, dtype=np.int64))
        save_npy(f / L.POSE_STAMPS, np.asarray(pose_stamp_s, dtype=np.float64))
        save_npy(f / L.POSES, np.asarray(poses_xyz_yaw, dtype=np.float64).reshape(-1, 4))
        save_npy(f / L.GPS_STAMPS, np.asarray(gps_stamp_s, dtype=np.float64))
        save_npy(f / L.GPS_LAT_LON, np.asarray(gps_lat_lon, dtype=np.float64).reshape(-1, 2))
        save_npy(f / L.GPS_ENU, np.asarray(gps_enu_m, dtype=np.float64).reshape(-1, 2))
        (f / L.MAP_IMAGE).parent.mkdir(parents=True, exist_ok=True)
        cv2.imwrite(str(f / L.MAP_IMAGE), np.ascontiguousarray(map_rgb[:, :, ::-1]))
        atomic_write_bytes(f / L.ROUTE, route.to_json().encode())
        has_truth = bool(self._truth_s)
        if has_truth:
            if len(self._truth_s) != self.frames:
                raise ValueError("truth_route_s_m given for some frames only")
            save_npy(f / L.TRUTH_ROUTE_S, np.asarray(self._truth_s, dtype=np.float64))
        manifest = Manifest(
            name=name,
            provenance=provenance,
            calibration=calibration,
            georef=georef,
            counts=Counts(self.frames, len(pose_stamp_s), len(gps_stamp_s), self._offsets[-1]),
            rates_hz=rates_hz,
            has_truth=has_truth,
        )
        atomic_write_bytes(f / L.MANIFEST, json.dumps(manifest.to_dict(), indent=1).encode())
        return manifest
