"""The one session reader: lazy, random access by frame index.

``Session.open(folder)`` parses the manifest and memory-maps the arrays (see
``navviz.session.layout`` for the folder tree). Images and laser scans are read on demand,
so opening costs the same for 100 or 36,000 frames and memory does not grow with length.
Every problem raises ``SessionError`` naming the file.
"""

from __future__ import annotations

import json
from functools import cached_property
from pathlib import Path

import cv2
import numpy as np
import numpy.typing as npt

from navviz.errors import SessionError
from navviz.session import files
from navviz.session import layout as L
from navviz.session.layout import DrawnRoute, LaserScan
from navviz.session.manifest import Manifest, ManifestError


def _load_npy(path: Path, dtype: npt.DTypeLike, shape: tuple[int | None, ...]) -> np.ndarray:
    """Memory-map ``path`` and check dtype and shape (None matches any length)."""
    files.check_regular(path)
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
    except (ValueError, OSError, EOFError, OverflowError) as exc:
        raise SessionError(path, f"unreadable or truncated .npy ({exc})") from None
    if arr.dtype != np.dtype(dtype):
        raise SessionError(path, f"expected dtype {np.dtype(dtype)}, got {arr.dtype}")
    if arr.ndim != len(shape) or any(s is not None and s != a for s, a in zip(shape, arr.shape)):
        want = tuple("N" if s is None else s for s in shape)
        raise SessionError(path, f"expected shape {want}, got {arr.shape}")
    return arr


class Session:
    """A logged drive opened for reading. Construct with ``Session.open(folder)``."""

    def __init__(self, folder: Path, manifest: Manifest) -> None:
        self.folder = folder
        self.manifest = manifest
        c = manifest.counts
        f = folder
        self.frame_stamp_s = _load_npy(f / L.FRAME_STAMPS, np.float64, (c.frames,))
        self.laser_offsets = _load_npy(f / L.LASER_OFFSETS, np.int64, (c.frames + 1,))
        self._points = _load_npy(f / L.LASER_POINTS, np.float32, (c.laser_points, 3))
        self._intensity = _load_npy(f / L.LASER_INTENSITY, np.uint8, (c.laser_points,))
        self._ring = _load_npy(f / L.LASER_RING, np.uint8, (c.laser_points,))
        self.pose_stamp_s = _load_npy(f / L.POSE_STAMPS, np.float64, (c.poses,))
        self.poses_xyz_yaw = _load_npy(f / L.POSES, np.float64, (c.poses, 4))
        self.gps_stamp_s = _load_npy(f / L.GPS_STAMPS, np.float64, (c.gps,))
        self.gps_lat_lon = _load_npy(f / L.GPS_LAT_LON, np.float64, (c.gps, 2))
        self.gps_enu_m = _load_npy(f / L.GPS_ENU, np.float64, (c.gps, 2))
        self.truth_route_s_m = (
            _load_npy(f / L.TRUTH_ROUTE_S, np.float64, (c.frames,)) if manifest.has_truth else None
        )
        self._check_timelines()

    def _check_timelines(self) -> None:
        """Stamps, poses and GPS finite and stamps increasing (O(frames), small next to the images):
        every later interpolation and projection relies on it."""
        f = self.folder
        for rel, arr in ((L.FRAME_STAMPS, self.frame_stamp_s), (L.POSE_STAMPS, self.pose_stamp_s),
                         (L.POSES, self.poses_xyz_yaw), (L.GPS_STAMPS, self.gps_stamp_s),
                         (L.GPS_LAT_LON, self.gps_lat_lon), (L.GPS_ENU, self.gps_enu_m)):
            bad = ~np.isfinite(np.asarray(arr))
            if bad.any():
                row = int(np.nonzero(bad)[0][0])
                raise SessionError(f / rel, f"{int(bad.any(axis=tuple(range(1, bad.ndim))).sum())} rows with "
                                   f"NaN or infinite values (first row {row})")
        for rel, arr in ((L.FRAME_STAMPS, self.frame_stamp_s), (L.POSE_STAMPS, self.pose_stamp_s),
                         (L.GPS_STAMPS, self.gps_stamp_s)):
            d = np.diff(np.asarray(arr))
            if (d <= 0).any():
                raise SessionError(f / rel, f"timestamps not strictly increasing at index {int(np.argmax(d <= 0)) + 1}")

    @classmethod
    def open(cls, folder: Path | str) -> Session:
        """Open a session folder; raises ``SessionError`` if it is not a readable session."""
        folder = Path(folder)
        if not folder.is_dir():
            raise SessionError(folder, "not a session folder (does not exist or is not a directory)")
        mpath = folder / L.MANIFEST
        if not mpath.exists() and not mpath.is_symlink():
            raise SessionError(mpath, "missing file (an unfinished or foreign folder?)")
        try:
            raw = json.loads(files.read_text(mpath, 16 * files.MiB))
        except (json.JSONDecodeError, RecursionError) as exc:
            raise SessionError(mpath, f"not valid JSON ({exc})") from None
        if not isinstance(raw, dict):
            raise SessionError(mpath, "expected a JSON object")
        try:
            manifest = Manifest.from_dict(raw)
        except ManifestError as exc:
            raise SessionError(mpath, str(exc)) from None
        return cls(folder, manifest)

    # -- sizes -------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self.manifest.name

    @property
    def num_frames(self) -> int:
        return self.manifest.counts.frames

    def __len__(self) -> int:
        return self.num_frames

    def _check_index(self, i: int) -> int:
        if not 0 <= i < self.num_frames:
            raise IndexError(f"frame {i} outside 0..{self.num_frames - 1} of {self.folder}")
        return int(i)

    # -- per-frame data ----------------------------------------------------------------
    def image_path(self, i: int) -> Path:
        return self.folder / L.CAMERA_IMAGE.format(index=self._check_index(i))

    def image_jpeg(self, i: int) -> bytes:
        """The stored JPEG bytes of frame ``i`` (for viewers that decode themselves)."""
        p = self.image_path(i)
        h, w = self.manifest.calibration.image_hw
        return files.read_bytes(p, 4 * h * w + files.MiB)

    def image(self, i: int) -> np.ndarray:
        """Camera image of frame ``i``: (H, W, 3) uint8 RGB."""
        p = self.image_path(i)
        data = self.image_jpeg(i)
        if len(data) < 4 or data[:2] != b"\xff\xd8" or data[-2:] != b"\xff\xd9":
            raise SessionError(p, "truncated or not a JPEG")
        img = files.decode_image(p, data, cv2.IMREAD_COLOR, expect_hw=self.manifest.calibration.image_hw)
        return img[:, :, ::-1].copy()

    def laser(self, i: int) -> LaserScan:
        """Laser scan of frame ``i`` in the vehicle frame (copies, safe to keep)."""
        i = self._check_index(i)
        a, b = int(self.laser_offsets[i]), int(self.laser_offsets[i + 1])
        if not 0 <= a <= b <= len(self._points):
            raise SessionError(self.folder / L.LASER_OFFSETS, f"offsets of frame {i} out of range")
        points = np.array(self._points[a:b])
        if not np.isfinite(points).all():
            raise SessionError(self.folder / L.LASER_POINTS, f"scan of frame {i} has NaN or infinite points")
        return LaserScan(points, np.array(self._intensity[a:b]), np.array(self._ring[a:b]))

    def truth_classes(self, i: int) -> np.ndarray | None:
        """Simulator truth class ids (H, W) uint8 of frame ``i``, or None without truth."""
        if not self.manifest.has_truth:
            return None
        p = self.folder / L.TRUTH_CLASSES.format(index=self._check_index(i))
        h, w = self.manifest.calibration.image_hw
        data = files.read_bytes(p, 4 * h * w + files.MiB)
        return files.decode_image(p, data, cv2.IMREAD_UNCHANGED, expect_hw=(h, w))

    # -- poses and GPS at frame times --------------------------------------------------
    def pose_at_frames(self, frames: np.ndarray | None = None) -> np.ndarray:
        """Precise pose (x, y, z, yaw) interpolated at frame stamps: (n, 4) float64."""
        t = self.frame_stamp_s if frames is None else self.frame_stamp_s[np.asarray(frames)]
        ps, P = self.pose_stamp_s, self.poses_xyz_yaw
        out = np.empty((len(np.atleast_1d(t)), 4))
        for k in range(3):
            out[:, k] = np.interp(t, ps, P[:, k])
        yaw = np.unwrap(P[:, 3])
        out[:, 3] = (np.interp(t, ps, yaw) + np.pi) % (2 * np.pi) - np.pi
        return out

    def gps_at_frames(self, frames: np.ndarray | None = None) -> np.ndarray:
        """Low-cost GPS ENU (x, y) interpolated at frame stamps: (n, 2) float64."""
        t = self.frame_stamp_s if frames is None else self.frame_stamp_s[np.asarray(frames)]
        g = self.gps_enu_m
        return np.stack([np.interp(t, self.gps_stamp_s, g[:, 0]), np.interp(t, self.gps_stamp_s, g[:, 1])], 1)

    # -- static data -------------------------------------------------------------------
    @cached_property
    def map_image(self) -> np.ndarray:
        """Plan-view map: (H, W, 3) uint8 RGB (read once, then cached)."""
        p = self.folder / L.MAP_IMAGE
        data = files.read_bytes(p, 256 * files.MiB)
        img = files.decode_image(p, data, cv2.IMREAD_COLOR, max_pixels=files.MAX_MAP_PIXELS)
        return img[:, :, ::-1].copy()

    @cached_property
    def route(self) -> DrawnRoute:
        """The drawn route (map pixels + heading labels)."""
        p = self.folder / L.ROUTE
        try:
            return DrawnRoute.from_dict(json.loads(files.read_text(p)))
        except (json.JSONDecodeError, KeyError, TypeError, ValueError, AttributeError, RecursionError) as exc:
            raise SessionError(p, f"malformed route ({exc})") from None

    @property
    def duration_s(self) -> float:
        return float(self.frame_stamp_s[-1] - self.frame_stamp_s[0])

    def distance_m(self) -> float:
        """Distance driven along the precise poses, metres."""
        xy = np.asarray(self.poses_xyz_yaw[:, :2])
        return float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1))) if len(xy) > 1 else 0.0
