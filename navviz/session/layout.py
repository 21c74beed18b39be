"""Path templates of the session folder and the small records stored in it.

A logged drive is a folder::

    sessions/<name>/
      manifest.json              schema_version, provenance, calibration, georef, counts, rates
      frames/stamp_s.npy         (N,) float64   camera frame timestamps, seconds, increasing
      camera/000000.jpg ...      N JPEG images, (H, W, 3) RGB once decoded
      laser/offsets.npy          (N + 1,) int64 scan i is rows offsets[i]:offsets[i+1]
      laser/points.npy           (M, 3) float32 laser points in the VEHICLE frame, metres
      laser/intensity.npy        (M,) uint8     return intensity
      laser/ring.npy             (M,) uint8     laser ring 0..15
      poses/stamp_s.npy          (P,) float64   precise (D-GPS) pose timestamps
      poses/xyz_yaw.npy          (P, 4) float64 x, y, z metres (world ENU), yaw radians
      gps/stamp_s.npy            (G,) float64   low-cost GPS fix timestamps (own rate)
      gps/lat_lon.npy            (G, 2) float64 WGS84 degrees
      gps/enu_m.npy              (G, 2) float64 the same fixes in local ENU metres
      map/map.png                plan-view map image (web-map style), RGB
      route/route.json           the drawn route: polyline in map pixels + heading labels
      alignment.json             (optional) DTW alignment + pins, written by navviz.route
      truth/route_s_m.npy        (optional, simulator) (N,) true arc length along the route
      truth/classes/000000.png   (optional, simulator) (H, W) uint8 class ids per frame
      truth/junctions.json       (optional, simulator) [{frame, xy_m, options, taken}] junctions passed

Arrays are ``.npy`` files opened memory-mapped, so opening is O(1) in drive length.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

MANIFEST = "manifest.json"
FRAME_STAMPS = "frames/stamp_s.npy"
CAMERA_DIR = "camera"
CAMERA_IMAGE = "camera/{index:06d}.jpg"
LASER_OFFSETS = "laser/offsets.npy"
LASER_POINTS = "laser/points.npy"
LASER_INTENSITY = "laser/intensity.npy"
LASER_RING = "laser/ring.npy"
POSE_STAMPS = "poses/stamp_s.npy"
POSES = "poses/xyz_yaw.npy"
GPS_STAMPS = "gps/stamp_s.npy"
GPS_LAT_LON = "gps/lat_lon.npy"
GPS_ENU = "gps/enu_m.npy"
MAP_IMAGE = "map/map.png"
ROUTE = "route/route.json"
ALIGNMENT = "alignment.json"
TRUTH_ROUTE_S = "truth/route_s_m.npy"
TRUTH_CLASSES = "truth/classes/{index:06d}.png"
TRUTH_JUNCTIONS = "truth/junctions.json"  # (optional, simulator) junctions on the route, see navviz.sim


@dataclass(frozen=True)
class HeadingLabel:
    """A heading label on a near-straight stretch of the drawn route: vertices
    ``start..end`` (inclusive) run along world heading ``heading_rad`` (ENU, CCW from x)."""

    start: int
    end: int
    heading_rad: float


@dataclass(frozen=True)
class DrawnRoute:
    """The route as a person drew it on the map: ``points_px: (K, 2) float64`` map pixels
    (u right, v down) in driving order, and the heading labels of its straight stretches."""

    points_px: np.ndarray
    heading_labels: tuple[HeadingLabel, ...]

    def __post_init__(self) -> None:
        pts = np.asarray(self.points_px, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
            raise ValueError(f"points_px: expected (K >= 2, 2), got {pts.shape}")
        if not np.all(np.isfinite(pts)):
            raise ValueError("points_px: contains NaN or infinite values")
        object.__setattr__(self, "points_px", pts)
        for lab in self.heading_labels:
            if not (0 <= lab.start <= lab.end < len(pts)) or not np.isfinite(lab.heading_rad):
                raise ValueError(f"heading label {lab}: indices outside 0..{len(pts) - 1}")

    def to_dict(self) -> dict[str, Any]:
        return {
            "points_px": self.points_px.tolist(),
            "heading_labels": [
                {"start": h.start, "end": h.end, "heading_rad": h.heading_rad} for h in self.heading_labels
            ],
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> DrawnRoute:
        labels = tuple(
            HeadingLabel(int(h["start"]), int(h["end"]), float(h["heading_rad"])) for h in d["heading_labels"]
        )
        return cls(np.asarray(d["points_px"], dtype=np.float64), labels)

    def to_json(self) -> str:
        return json.dumps(self.to_dict())


@dataclass(frozen=True)
class LaserScan:
    """One laser scan in the vehicle frame: ``points_vehicle_m: (M, 3) float32``,
    ``intensity: (M,) uint8``, ``ring: (M,) uint8``."""

    points_vehicle_m: np.ndarray
    intensity: np.ndarray
    ring: np.ndarray
