"""Weak path labels ("Real path collection" of the paper, after Tang et al. 2017).

The area the vehicle drives over next is traversable. For frame i:

1. the future trajectory (precise poses from frame i on, in frame i's vehicle frame) is
   cut at ``max_distance_m`` and where it first runs into a laser obstacle (a point in
   the obstacle height band within half the vehicle width of it: the way is blocked now,
   whatever the vehicle did later);
2. the band it sweeps (``vehicle_width_m``) is projected into the image (flat ground);
3. pixels of that band hidden behind an obstacle are removed: each laser point in the
   band is drawn as a column from itself down to the ground, widened by
   ``occluder_dilate_px``, with its camera depth; a band pixel whose ground point is
   farther than the nearest column over it (by ``occlusion_margin_m``) is occluded;
4. the other pixels are ``obstacle`` (laser points above ``obstacle_min_z_m`` and their
   columns, dilated by ``obstacle_dilate_px``) or ``unknown``.

The three masks are disjoint and cover the image.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np
from scipy.spatial import cKDTree

from navviz.errors import NavvizError
from navviz.labels.footprint import footprint_mask
from navviz.labels.projection import pixel_ground_xy, project_vehicle_points
from navviz.labels.trajectory import future_trajectory_vehicle
from navviz.session import Calibration, LaserScan, Session


@dataclass(frozen=True)
class LabelConfig:
    """Settings of the weak labels."""

    vehicle_width_m: float = 1.6  # swept band width (a car is ~1.8 m; a little less keeps off kerbs)
    max_distance_m: float = 30.0  # trajectory length labelled, metres of arc length
    spacing_m: float = 0.25  # trajectory resampling step along the arc
    obstacle_min_z_m: float = 0.3  # obstacle band bottom (above kerbs and road noise)
    obstacle_max_z_m: float = 2.0  # obstacle band top (the vehicle passes under higher things)
    blocked_margin_m: float = 0.0  # extra lateral margin when cutting at the first obstacle
    occlusion_margin_m: float = 0.5  # a column must be this much nearer than the ground to occlude
    occluder_dilate_px: int = 2  # horizontal widening of the occluder columns (laser gaps)
    obstacle_dilate_px: int = 3  # dilation of the obstacle mask

    def __post_init__(self) -> None:
        for name in ("vehicle_width_m", "max_distance_m", "spacing_m"):
            if not getattr(self, name) > 0:
                raise NavvizError(f"LabelConfig.{name} must be > 0, got {getattr(self, name)}")
        if not 0 <= self.obstacle_min_z_m < self.obstacle_max_z_m:
            raise NavvizError(f"LabelConfig: obstacle band {self.obstacle_min_z_m}..{self.obstacle_max_z_m} m is empty")
        for name in ("blocked_margin_m", "occlusion_margin_m", "occluder_dilate_px", "obstacle_dilate_px"):
            if getattr(self, name) < 0:
                raise NavvizError(f"LabelConfig.{name} must be >= 0, got {getattr(self, name)}")


@dataclass(frozen=True)
class PathLabel:
    """Weak label of one frame: disjoint (H, W) bool masks covering the image, plus the
    centre line used (``trajectory_vehicle_xy_m: (n, 2)`` metres, cut where blocked) and
    whether a laser obstacle cut it (``blocked``: the label ends at an obstacle, not at its
    length limit or the drive's end)."""

    path_mask: np.ndarray
    obstacle_mask: np.ndarray
    unknown_mask: np.ndarray
    trajectory_vehicle_xy_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    blocked: bool = False


def cut_at_obstacle(xy_m: np.ndarray, obstacle_xy_m: np.ndarray, radius_m: float) -> np.ndarray:
    """The trajectory ``xy_m: (n, 2)`` up to (not including) its first point within
    ``radius_m`` of an obstacle point ``obstacle_xy_m: (m, 2)``."""
    if len(obstacle_xy_m) == 0 or len(xy_m) == 0:
        return xy_m
    dist, _ = cKDTree(obstacle_xy_m).query(xy_m, distance_upper_bound=radius_m)
    blocked = np.nonzero(np.isfinite(dist))[0]
    return xy_m if len(blocked) == 0 else xy_m[: blocked[0]]


def column_depth_image(points_vehicle_m: np.ndarray, calibration: Calibration) -> np.ndarray:
    """(H, W) float32 nearest camera depth of the vertical columns under ``points: (M, 3)``
    (from each point down to the ground, one pixel wide); +inf where there is none."""
    h, w = calibration.image_hw
    depth_img = np.full((h, w), np.inf, np.float32)
    if len(points_vehicle_m) == 0:
        return depth_img
    base = points_vehicle_m.copy()
    base[:, 2] = 0.0
    uv_t, d_t, ok_t = project_vehicle_points(points_vehicle_m, calibration)
    uv_b, _, _ = project_vehicle_points(base, calibration)
    ok = ok_t & (d_t > 0)
    uv_t, uv_b, d = uv_t[ok].astype(np.float64), uv_b[ok].astype(np.float64), d_t[ok]
    n = np.clip(np.ceil(np.abs(uv_b[:, 1] - uv_t[:, 1])).astype(np.int64), 0, h) + 1
    seg = np.repeat(np.arange(len(n)), n)
    f = (np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)) / np.maximum(np.repeat(n - 1, n), 1)
    u = np.floor(uv_t[seg, 0] + f * (uv_b[seg, 0] - uv_t[seg, 0])).astype(np.int64)
    v = np.floor(uv_t[seg, 1] + f * (uv_b[seg, 1] - uv_t[seg, 1])).astype(np.int64)
    inside = (u >= 0) & (u < w) & (v >= 0) & (v < h)
    np.minimum.at(depth_img.reshape(-1), (v * w + u)[inside], d[seg][inside])
    return depth_img


def label_from_geometry(
    trajectory_vehicle_xy_m: np.ndarray, scan: LaserScan, calibration: Calibration, config: LabelConfig = LabelConfig()
) -> PathLabel:
    """The weak label of one frame from its future trajectory (n, 2) and laser scan."""
    pts = np.asarray(scan.points_vehicle_m, dtype=np.float32).reshape(-1, 3)
    z = pts[:, 2]
    band = pts[(z >= config.obstacle_min_z_m) & (z <= config.obstacle_max_z_m)]
    above = pts[z >= config.obstacle_min_z_m]
    radius = config.vehicle_width_m / 2 + config.blocked_margin_m
    full = np.asarray(trajectory_vehicle_xy_m, np.float64)
    traj = cut_at_obstacle(full, band[:, :2].astype(np.float64), radius)
    ground_xy, ground_depth, hit = pixel_ground_xy(calibration)
    h, w = calibration.image_hw
    path = np.zeros((h, w), bool)
    if len(traj) > 0:
        path = footprint_mask(traj, config.vehicle_width_m, calibration, config.max_distance_m,
                              pixel_ground=(ground_xy, ground_depth, hit))
    columns = column_depth_image(band, calibration)
    occluder = columns
    if config.occluder_dilate_px > 0:
        occluder = cv2.erode(columns, np.ones((1, 2 * config.occluder_dilate_px + 1), np.uint8))
    path &= ~(occluder + config.occlusion_margin_m < ground_depth)
    obstacle = np.isfinite(columns)
    uv, _, ok = project_vehicle_points(above, calibration)
    ij = np.floor(uv[ok]).astype(np.int64)
    obstacle[np.clip(ij[:, 1], 0, h - 1), np.clip(ij[:, 0], 0, w - 1)] = True
    if config.obstacle_dilate_px > 0:
        k = 2 * config.obstacle_dilate_px + 1
        obstacle = cv2.dilate(obstacle.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
    obstacle &= ~path
    return PathLabel(path, obstacle, ~(path | obstacle), traj, blocked=len(traj) < len(full))


def weak_label(session: Session, frame: int, config: LabelConfig = LabelConfig()) -> PathLabel:
    """Weak path label of frame ``frame`` of a session (see the module docstring)."""
    traj = future_trajectory_vehicle(session, frame, config.max_distance_m, config.spacing_m)
    return label_from_geometry(traj, session.laser(frame), session.manifest.calibration, config)
