"""The one session validator: every check the reader skips to stay O(1) at open time."""

from __future__ import annotations

import os
import stat
from pathlib import Path
from typing import Any

import numpy as np

from navviz.errors import SessionError
from navviz.session import files
from navviz.session import layout as L
from navviz.session.reader import Session
from navviz.session.stale import stale_reasons


def _finite(path: Path, arr: np.ndarray, what: str) -> list[SessionError]:
    bad = ~np.isfinite(np.asarray(arr))
    if bad.any():
        rows = np.unique(np.nonzero(bad)[0])
        return [SessionError(path, f"{what}: {len(rows)} rows with NaN or infinite values (first row {rows[0]})")]
    return []


def _increasing(path: Path, arr: np.ndarray, what: str) -> list[SessionError]:
    if len(arr) > 1 and not np.all(np.diff(arr) > 0):
        k = int(np.argmin(np.diff(arr) > 0))
        return [SessionError(path, f"{what}: timestamps not strictly increasing at index {k + 1}")]
    return []


def _check_jpeg(path: Path, hw: tuple[int, int]) -> SessionError | None:
    """Markers and the frame header's size (the first 64 KiB and the last 2 bytes only)."""
    try:
        files.check_regular(path, 4 * hw[0] * hw[1] + files.MiB)
        with open(path, "rb") as f:
            head = f.read(65536)
            f.seek(-2, 2)
            tail = f.read(2)
    except SessionError as exc:
        return exc
    except OSError:
        return SessionError(path, "truncated or unreadable camera image")
    if head[:2] != b"\xff\xd8" or tail != b"\xff\xd9":
        return SessionError(path, "truncated or not a JPEG (missing start or end marker)")
    size = files.jpeg_size(head)
    if size is None:
        return SessionError(path, "not a JPEG (no frame header in its first 64 KiB)")
    if size != tuple(hw):
        return SessionError(path, f"expected {hw[0]}x{hw[1]} pixels, the header says {size[0]}x{size[1]}")
    return None


def _check_tree(folder: Path) -> list[SessionError]:
    """Every entry of the session is a regular file or folder inside it (no FIFO, device or
    socket; no symlink that leads out of the session or nowhere)."""
    errs: list[SessionError] = []
    root = folder.resolve()
    for dirpath, dirnames, filenames in os.walk(folder):
        for name in dirnames + filenames:
            p = Path(dirpath) / name
            if p.is_symlink():
                try:
                    target = p.resolve(strict=True)
                except (OSError, RuntimeError):
                    errs.append(SessionError(p, "symlink to nothing (or a loop)"))
                    continue
                if not target.is_relative_to(root):
                    errs.append(SessionError(p, f"symlink leads out of the session (to {target})"))
                    continue
            if name in filenames:
                mode = p.stat().st_mode if not p.is_symlink() else p.resolve().stat().st_mode
                if not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
                    errs.append(SessionError(p, "not a regular file (a FIFO, device or socket)"))
    return errs


def _check_laser(s: Session) -> list[SessionError]:
    """Finite laser points, in chunks (the array can be far larger than memory)."""
    pts, step = s._points, 1 << 22
    for a in range(0, len(pts), step):
        bad = ~np.isfinite(np.asarray(pts[a:a + step])).all(axis=1)
        if bad.any():
            return [SessionError(s.folder / L.LASER_POINTS, f"point {a + int(np.argmax(bad))} is NaN or infinite")]
    return []


def validate(folder: Path | str, decode_every: int = 0) -> list[SessionError]:
    """All problems of a session (empty list if it is sound).

    Checks that every entry is a regular file or folder inside the session (no FIFO, device,
    or symlink leading out), opens it with the reader, then checks timestamps, finite values,
    laser offsets and points, every JPEG's markers and header size (and fully decodes every
    ``decode_every``-th image when > 0), the map and route, and the truth files the manifest
    promises. (``navviz validate`` also checks ``alignment.json``, see navviz.route.store.)
    """
    tree = _check_tree(Path(folder)) if Path(folder).is_dir() else []
    try:
        s = Session.open(folder)
    except SessionError as exc:
        return [*tree, exc]
    f, errs = s.folder, tree
    if s.manifest.counts.poses < 2:
        errs.append(SessionError(f / L.POSES, "a single precise pose: a trajectory needs at least 2"))
    errs += _increasing(f / L.FRAME_STAMPS, s.frame_stamp_s, "frame stamps")
    errs += _increasing(f / L.POSE_STAMPS, s.pose_stamp_s, "pose stamps")
    errs += _increasing(f / L.GPS_STAMPS, s.gps_stamp_s, "GPS stamps")
    errs += _finite(f / L.POSES, s.poses_xyz_yaw, "poses")
    errs += _finite(f / L.GPS_LAT_LON, s.gps_lat_lon, "GPS lat/lon")
    errs += _finite(f / L.GPS_ENU, s.gps_enu_m, "GPS ENU")
    off = np.asarray(s.laser_offsets)
    if off[0] != 0 or off[-1] != s.manifest.counts.laser_points or np.any(np.diff(off) < 0):
        errs.append(SessionError(f / L.LASER_OFFSETS, "offsets must start at 0, never decrease and end at the point count"))
    for i in range(s.num_frames):
        e = _check_jpeg(s.image_path(i), s.manifest.calibration.image_hw)
        if e is None and decode_every > 0 and i % decode_every == 0:
            try:
                s.image(i)
            except SessionError as exc:
                e = exc
        if e is not None:
            errs.append(e)
        if s.manifest.has_truth and not (f / L.TRUTH_CLASSES.format(index=i)).exists():
            errs.append(SessionError(f / L.TRUTH_CLASSES.format(index=i), "missing truth class image"))
    for load in (lambda: s.map_image, lambda: s.route):
        try:
            load()
        except SessionError as exc:
            errs.append(exc)
    errs += _check_laser(s)
    if s.truth_route_s_m is not None:
        errs += _finite(f / L.TRUTH_ROUTE_S, s.truth_route_s_m, "truth route s")
    return errs


def summary(s: Session) -> dict[str, Any]:
    """What ``navviz info`` prints: frames, duration, km driven, sensors, rates, provenance."""
    m = s.manifest
    return {
        "name": m.name,
        "folder": str(s.folder),
        "schema_version": m.schema_version,
        "frames": m.counts.frames,
        "duration_s": round(s.duration_s, 3),
        "km_driven": round(s.distance_m() / 1000.0, 4),
        "sensors": {
            "camera": {"image_hw": list(m.calibration.image_hw), "rate_hz": m.rates_hz["camera"]},
            "laser": {
                "points_total": m.counts.laser_points,
                "points_per_scan": round(m.counts.laser_points / max(m.counts.frames, 1), 1),
                "rate_hz": m.rates_hz["laser"],
            },
            "precise_pose": {"count": m.counts.poses, "rate_hz": m.rates_hz["pose"]},
            "gps": {"count": m.counts.gps, "rate_hz": m.rates_hz["gps"]},
        },
        "provenance": m.provenance.to_dict(),
        "has_truth": m.has_truth,
        "alignment": {"saved": (s.folder / L.ALIGNMENT).is_file(), "stale": stale_reasons(s.folder)},
    }
