"""The ego driver: stays on the road, never touches anything, slows in turns, yields."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.session import classes as C
from navviz.sim import SimConfig, drive
from navviz.sim.boxes import Boxes, overlaps, rect_corners


def _ego_corners(d, i):
    x, y, _, yaw = d.poses_xyz_yaw[i]
    length, width, ahead = d.ego_size
    c = np.array([x, y]) + ahead * np.array([np.cos(yaw), np.sin(yaw)])
    return rect_corners(c, yaw, length / 2, width / 2)


@pytest.fixture(scope="module", params=[("demo", 3, None), ("train", 4, 600)])
def driven(world, request):
    route, seed, frames = request.param
    cfg = SimConfig(route=route, drive_seed=seed, frames=frames, cars=12, cyclists=4, pedestrians=20, crossers=12)
    return drive(world, cfg)


def test_never_collides(world, driven):
    d = driven
    for i in range(len(d.s_m)):
        boxes = Boxes.concat([world.static, d.moving[i]])
        ego = _ego_corners(d, i)
        near = np.linalg.norm(boxes.center_xy - ego.mean(0), axis=1) < 40
        hit = overlaps(ego, boxes.corners_xy()[near])
        assert not hit.any(), f"frame {i}: ego overlaps {boxes.cls[near][hit]}"


def test_stays_on_the_road(world, driven):
    d = driven
    corners = np.concatenate([_ego_corners(d, i) for i in range(len(d.s_m))])
    assert np.isin(world.class_at(corners), C.DRIVABLE).all()


def test_moves_forward_slower_in_turns(driven):
    d = driven
    assert np.all(np.diff(d.s_m) >= 0)
    speed = np.diff(d.s_m) * 10.0
    assert speed.max() <= 8.0 + 1e-6
    curv = np.abs(np.interp(d.s_m[:-1], d.path.s_m, d.path.curvature))
    turning, straight = speed[curv > 0.05], speed[curv < 0.005]
    assert len(turning) and turning.mean() < 0.75 * straight.max()


def test_wander_is_bounded_and_lively(driven):
    d = driven
    xy, _ = d.path.at(d.s_m)
    lateral = np.linalg.norm(d.poses_xyz_yaw[:, :2] - xy, axis=1)
    assert lateral.max() <= 0.6 + 1e-6
    assert lateral.std() > 0.03


def test_yields_to_a_stopped_car_and_a_pedestrian(world):
    from navviz.sim.agents import Pedestrian
    from navviz.sim.driver import Traffic, Vehicle
    from navviz.sim.paths import lane_path

    path = lane_path(world.graph, [(0, 1), (1, 1)])
    ego = Vehicle(0, path, 5.0, 8.0)
    blocker = Vehicle(1, path, 60.0, 1e-6)  # a car standing in the lane
    traffic = Traffic([ego, blocker], np.zeros((0, 2)), [], np.random.default_rng(0), 0.0, 30.0, 0.0)
    for _ in range(300):
        traffic.step(0.1)
    gap = (blocker.s_m + blocker.centre_ahead_m - blocker.length_m / 2) - ego.front_s
    assert ego.v_mps < 0.05 and 1.0 < gap < 6.0
    xy, _ = path.at(40.0)
    walker = Pedestrian(2, np.array([xy, xy + 0.01]), 0.0, 0.0)
    ego2 = Vehicle(0, path, 5.0, 8.0)
    traffic = Traffic([ego2], np.zeros((0, 2)), [walker], np.random.default_rng(0), 0.0, 30.0, 0.0)
    for _ in range(300):
        traffic.step(0.1)
    assert ego2.v_mps < 0.05 and 40.0 - ego2.front_s > 1.0
