"""Corrupted copies of a small session: each entry of ``CORRUPTIONS`` breaks one thing the way
a crash, a clumsy user or an attacker would (wrong-typed manifest values, FIFOs, links to
/dev/zero, huge or garbage images, NaN arrays, bad alignment files, links out of the session).

``make_base(folder)`` writes the 20-frame drive (with a saved alignment) they start from.
"""

from __future__ import annotations

import json
import os
import shutil
import struct
from collections.abc import Callable
from pathlib import Path

import cv2
import numpy as np
from factories import write_tiny_session

from navviz.route import align_session, save_alignment
from navviz.session import Session
from navviz.session import layout as L

FRAME = 1  # the frame the per-frame commands look at; corruptions of one image hit it


def make_base(folder: Path) -> Path:
    """The uncorrupted 20-frame session, with alignment revision 1 saved."""
    write_tiny_session(folder, frames=20)
    save_alignment(folder, align_session(Session.open(folder)), expected_revision=0)
    return folder


def _edit_json(rel: str, edit: Callable[[dict], object]) -> Callable[[Path], None]:
    def apply(folder: Path) -> None:
        p = folder / rel
        d = json.loads(p.read_text())
        new = edit(d)
        p.write_text(json.dumps(d if new is None else new))
    return apply


def _set(rel: str, keys: tuple, value: object) -> Callable[[Path], None]:
    def edit(d: dict) -> None:
        for k in keys[:-1]:
            d = d[k]
        d[keys[-1]] = value
    return _edit_json(rel, edit)


def _manifest(*keys_value: object) -> Callable[[Path], None]:
    *keys, value = keys_value
    return _set(L.MANIFEST, tuple(keys), value)


def _alignment(*keys_value: object) -> Callable[[Path], None]:
    *keys, value = keys_value
    return _set(L.ALIGNMENT, tuple(keys), value)


def _replace(rel: str, make: Callable[[Path], None]) -> Callable[[Path], None]:
    def apply(folder: Path) -> None:
        p = folder / rel
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p)
        elif p.exists() or p.is_symlink():
            p.unlink()
        make(p)
    return apply


def _fifo(rel: str) -> Callable[[Path], None]:
    return _replace(rel, lambda p: os.mkfifo(p))


def _symlink(rel: str, target: str) -> Callable[[Path], None]:
    return _replace(rel, lambda p: p.symlink_to(target))


def _bytes(rel: str, data: bytes) -> Callable[[Path], None]:
    return _replace(rel, lambda p: p.write_bytes(data))


def _npy(rel: str, edit: Callable[[np.ndarray], np.ndarray]) -> Callable[[Path], None]:
    def apply(folder: Path) -> None:
        p = folder / rel
        arr = edit(np.array(np.load(p)))
        p.unlink()
        np.save(p, arr)
    return apply


def _jpeg(h: int, w: int) -> bytes:
    return cv2.imencode(".jpg", np.full((h, w, 3), 128, np.uint8))[1].tobytes()


def _huge_jpeg_header(data: bytes, h: int = 20000, w: int = 20000) -> bytes:
    """A small JPEG whose SOF0 frame header claims ``h`` x ``w`` pixels."""
    k = data.index(b"\xff\xc0")
    return data[:k + 5] + struct.pack(">HH", h, w) + data[k + 9:]


def _garbage_jpeg() -> bytes:
    return b"\xff\xd8" + np.random.default_rng(0).integers(0, 255, 3000, dtype=np.uint8).tobytes() + b"\xff\xd9"


def _png_huge_header(folder: Path) -> None:
    p = folder / L.MAP_IMAGE
    data = bytearray(p.read_bytes())
    data[16:24] = struct.pack(">II", 60000, 60000)  # IHDR width, height (CRC now wrong)
    p.write_bytes(bytes(data))


def _single_pose(folder: Path) -> None:
    for rel in (L.POSE_STAMPS, L.POSES):
        _npy(rel, lambda a: a[:1])(folder)
    _manifest("counts", "poses", 1)(folder)


def _one_point_route(folder: Path) -> None:
    _edit_json(L.ROUTE, lambda d: d.update(points_px=d["points_px"][:1], heading_labels=[]))(folder)


def _nan_row(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a[3] = np.nan
    return a


CAM = L.CAMERA_IMAGE.format(index=FRAME)

CORRUPTIONS: dict[str, Callable[[Path], None]] = {
    # manifest values of the wrong type or out of range
    "manifest_frames_word": _manifest("counts", "frames", "forty"),
    "manifest_frames_nan": _manifest("counts", "frames", float("nan")),
    "manifest_frames_huge": _manifest("counts", "frames", 10**15),
    "manifest_frames_float": _manifest("counts", "frames", 20.5),
    "manifest_gps_zero": _manifest("counts", "gps", 0),
    "manifest_schema_word": _manifest("schema_version", "one"),
    "manifest_image_hw_ab": _manifest("calibration", "image_hw", "ab"),
    "manifest_image_hw_huge": _manifest("calibration", "image_hw", [100000, 100000]),
    "manifest_lat_lon_word": _manifest("georef", "origin_lat_lon", ["north", 0]),
    "manifest_rate_word": _manifest("rates_hz", "camera", "fast"),
    "manifest_rate_inf": _manifest("rates_hz", "camera", float("inf")),
    "manifest_params_str": _manifest("provenance", "params", "x"),
    "manifest_name_list": _manifest("name", ["a"]),
    "manifest_K_singular": _manifest("calibration", "K", [[0, 0, 48], [0, 0, 32], [0, 0, 1]]),
    "manifest_has_truth_str": _manifest("has_truth", "no"),
    "manifest_not_object": _bytes(L.MANIFEST, b"[1, 2]"),
    "manifest_fifo": _fifo(L.MANIFEST),
    "manifest_dir": _replace(L.MANIFEST, lambda p: p.mkdir()),
    "manifest_dev_zero": _symlink(L.MANIFEST, "/dev/zero"),
    # non-regular and oversize files
    "route_fifo": _fifo(L.ROUTE),
    "camera_fifo": _fifo(CAM),
    "camera_dev_zero": _symlink(CAM, "/dev/zero"),
    "camera_dir": _replace(CAM, lambda p: p.mkdir()),
    "camera_loop_link": _symlink(CAM, CAM.split("/")[-1]),
    "camera_huge_header": lambda f: (f / CAM).write_bytes(_huge_jpeg_header((f / CAM).read_bytes())),
    "camera_wrong_size": _bytes(CAM, _jpeg(32, 48)),
    "camera_garbage": _bytes(CAM, _garbage_jpeg()),
    "camera_link_outside": _symlink(CAM, "/etc/hostname"),
    "poses_fifo": _fifo(L.POSES),
    "poses_dev_zero": _symlink(L.POSES, "/dev/zero"),
    "map_huge_header": _png_huge_header,
    "map_fifo": _fifo(L.MAP_IMAGE),
    # arrays with NaN, too few rows, or out of range
    "poses_nan": _npy(L.POSES, _nan_row),
    "frame_stamps_nan": _npy(L.FRAME_STAMPS, _nan_row),
    "gps_enu_nan": _npy(L.GPS_ENU, _nan_row),
    "laser_points_nan": _npy(L.LASER_POINTS, _nan_row),
    "laser_offsets_wild": _npy(L.LASER_OFFSETS, lambda a: np.where(np.arange(len(a)) == 2, 10**12, a)),
    "single_pose": _single_pose,
    "route_one_point": _one_point_route,
    "route_not_json": _bytes(L.ROUTE, b"{not json"),
    "route_nan": _edit_json(L.ROUTE, lambda d: d.update(points_px=[[float("nan"), 0.0], [1.0, 1.0]])),
    # alignment.json
    "alignment_not_json": _bytes(L.ALIGNMENT, b"{oops"),
    "alignment_list": _bytes(L.ALIGNMENT, b"[]"),
    "alignment_schema": _alignment("schema", "other"),
    "alignment_frames": _alignment("num_frames", 7),
    "alignment_route_index_word": _alignment("result", "route_index", ["a"] * 20),
    "alignment_route_index_wild": _alignment("result", "route_index", [10**9] * 20),
    "alignment_s_nan": _alignment("result", "s_m", [float("nan")] * 20),
    "alignment_pins_str": _alignment("pins", "x"),
    "alignment_pin_wild": _alignment("pins", [{"frame": 10**6, "route_index": -5, "kind": "pin"}]),
    "alignment_spacing_zero": _alignment("settings", "spacing_m", 0),
    "alignment_revision_word": _alignment("revision", "three"),
    "alignment_fifo": _fifo(L.ALIGNMENT),
}
