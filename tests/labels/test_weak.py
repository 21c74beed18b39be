"""Weak labels on a tiny flat world written with the session writer."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from flat_world import straight_poses, wall_points, write_flat_world

from navviz.errors import NavvizError
from navviz.labels import LabelConfig, future_trajectory_vehicle, pixel_ground_xy, weak_label
from navviz.session import Session


def _check_partition(lab) -> None:
    total = lab.path_mask.astype(int) + lab.obstacle_mask + lab.unknown_mask
    assert (total == 1).all()


def test_open_road_label_is_the_band_ahead(tmp_path: Path) -> None:
    s = Session.open(write_flat_world(tmp_path / "w", straight_poses(), [np.zeros((0, 3))]))
    traj = future_trajectory_vehicle(s, 10, 30.0, 0.25)
    np.testing.assert_allclose(traj[:, 1], 0.0, atol=1e-9)
    assert traj[-1, 0] == pytest.approx(30.0)
    lab = weak_label(s, 10, LabelConfig(vehicle_width_m=1.6, max_distance_m=25.0))
    _check_partition(lab)
    xy, _, hit = pixel_ground_xy(s.manifest.calibration)
    g = xy[lab.path_mask]
    assert lab.path_mask.sum() > 300
    assert (np.abs(g[:, 1]) <= 0.8 + 0.04).all() and (np.hypot(g[:, 0], g[:, 1]) <= 25.0).all()
    # every road pixel of the band ahead is labelled path
    band = hit & (np.abs(xy[..., 1]) < 0.7) & (xy[..., 0] < 24.0)
    assert lab.path_mask[band].all()
    assert not lab.obstacle_mask.any()
    assert not lab.blocked  # it ends at its length limit


def test_wall_across_the_road_cuts_the_path(tmp_path: Path) -> None:
    wall = wall_points(15.0, -3.0, 3.0)
    s = Session.open(write_flat_world(tmp_path / "w", straight_poses(), [wall]))
    lab = weak_label(s, 0)
    _check_partition(lab)
    xy, _, _ = pixel_ground_xy(s.manifest.calibration)
    assert lab.path_mask.sum() > 200
    assert 13.5 < xy[lab.path_mask][:, 0].max() < 15.0  # runs up to the wall, not beyond
    assert lab.trajectory_vehicle_xy_m[-1, 0] < 15.0
    assert lab.blocked
    # the wall is labelled obstacle where it stands in the image
    assert lab.obstacle_mask.sum() > 100


def test_a_box_beside_the_road_occludes_the_path_behind_it(tmp_path: Path) -> None:
    # the road curves left behind a box standing left of the lane at 9-10 m
    a = np.linspace(0, np.pi / 2, 150)
    r = 12.0
    x, y = 8.0 + r * np.sin(a), r * (1 - np.cos(a))
    poses = np.stack([np.r_[np.arange(0, 8, 0.4), x], np.r_[np.zeros(20), y], np.zeros(170),
                      np.r_[np.zeros(20), a]], 1)
    box = np.vstack([wall_points(9.0, 1.5, 3.5), wall_points(10.0, 1.5, 3.5)])
    s_free = Session.open(write_flat_world(tmp_path / "free", poses, [np.zeros((0, 3))]))
    s_box = Session.open(write_flat_world(tmp_path / "box", poses, [box]))
    cfg = LabelConfig(max_distance_m=25.0)
    free, boxed = weak_label(s_free, 0, cfg), weak_label(s_box, 0, cfg)
    hidden = free.path_mask & ~boxed.path_mask
    assert hidden.sum() > 50
    assert (boxed.path_mask <= free.path_mask).all()
    # what disappears lies behind the box (farther than it, on the curve), and is now obstacle
    xy, _, _ = pixel_ground_xy(s_box.manifest.calibration)
    assert (xy[hidden][:, 0] > 10.0).all()
    assert boxed.obstacle_mask[hidden].mean() > 0.9


def test_label_config_is_validated() -> None:
    with pytest.raises(NavvizError):
        LabelConfig(vehicle_width_m=0)
    with pytest.raises(NavvizError):
        LabelConfig(obstacle_min_z_m=2.0, obstacle_max_z_m=1.0)
