"""Kernels, trajectory NLL, the planner and the exports on small generated scenes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from costmap_world import camera, path_image, scan, straight, wall

from navviz.costmap import (
    CostMapConfig,
    GridConfig,
    PlannerConfig,
    build_cost_map,
    build_lattice,
    cost_map_mesh,
    path_deviation,
    plan_path,
    render_cost_map,
    save_ros_map,
    trajectory_nll,
)
from navviz.labels import resample_polyline


@pytest.fixture(scope="module")
def lattice():
    return build_lattice(PlannerConfig(), GridConfig())


def test_kernels_raise_the_path_and_sink_the_obstacles() -> None:
    cal = camera()
    obst = wall(14.0, 3.0, 4.0)
    cm = build_cost_map(path_image(straight(), cal), scan(obst), cal)
    on_path = cm.potential_at(np.array([[10.0, 0.0], [20.0, 0.0]]))
    off_path = cm.potential_at(np.array([[10.0, -5.0], [20.0, 6.0]]))
    assert (on_path > 0.95).all() and (off_path < 0.05).all()
    near, at = cm.potential_at(np.array([[14.0, 2.5], [14.05, 3.5]]))
    assert at == 0.0 and near < 0.8  # the negative kernel reaches beyond the obstacle cell
    assert np.allclose(cm.cost, -np.log(cm.potential + 1e-3))
    # the potential falls off across the path's edge (positive kernel), not as a step
    edge = cm.potential_at(np.stack([np.full(11, 10.0), np.linspace(0.0, 2.0, 11)], 1))
    assert (np.diff(edge) <= 1e-6).all() and 0.05 < edge[5] < 0.95


def test_a_straight_trajectory_on_the_path_beats_one_across_an_obstacle() -> None:
    cal = camera()
    cm = build_cost_map(path_image(straight(), cal), scan(wall(9.0, 2.0, 6.0)), cal)
    along = resample_polyline(straight(10.0), 0.2)
    across = resample_polyline(np.array([[0.0, 0.0], [10.0, 5.0]]), 0.2)
    nll_along, nll_across = trajectory_nll(cm, along), trajectory_nll(cm, across)
    assert nll_along < 0.1 < nll_across
    assert 0.9 < np.exp(-nll_along) <= 1.0
    assert np.isnan(trajectory_nll(cm, np.zeros((0, 2))))


def test_near_field_rules_cover_the_blind_zone() -> None:
    cal = camera()
    path = path_image(straight(), cal)
    near = np.array([[1.0, 0.0], [4.0, 0.0]])  # under the vehicle and below the image
    full = build_cost_map(path, scan(np.zeros((0, 3))), cal)
    bare = build_cost_map(path, scan(np.zeros((0, 3))), cal, CostMapConfig(near_fill_m=0.0, ego_box_m=None))
    ixy = full.cell_of(near)[0]
    assert (full.potential_at(near) > 0.9).all() and full.known[ixy[:, 0], ixy[:, 1]].all()
    assert np.allclose(bare.potential_at(near), 0.5) and not bare.known[ixy[:, 0], ixy[:, 1]].any()
    # the near fill continues what the model says at the view's near edge (here: nothing),
    # the ego box covers only what the near fill does not reach
    empty = build_cost_map(np.zeros(cal.image_hw, np.float32), scan(np.zeros((0, 3))), cal,
                           CostMapConfig(near_fill_m=1.5))
    under, ahead = empty.potential_at(np.array([[0.5, 0.0], [4.3, 0.0]]))
    assert under > 0.9 and ahead < 0.05


def test_the_planner_avoids_a_wall(lattice) -> None:
    cal = camera()
    path = path_image(straight(), cal, width_m=8.0)  # a wide road
    free = plan_path(build_cost_map(path, scan(np.zeros((0, 3))), cal), lattice=lattice)
    assert free.clear and abs(free.xy_vehicle_m[-1, 1]) < 0.5  # straight on
    blocked = build_cost_map(path, scan(wall(12.0, -1.5, 1.5)), cal)
    p = plan_path(blocked, lattice=lattice)
    assert p.clear and p.min_clearance_m >= 0.9
    ixy, inside = blocked.cell_of(p.xy_vehicle_m)
    assert not blocked.obstacle_layer[ixy[inside, 0], ixy[inside, 1]].any()
    assert abs(np.interp(12.0, p.xy_vehicle_m[:, 0], p.xy_vehicle_m[:, 1])) > 1.5 + 0.9 - 0.1


def test_the_stop_cost_decides_between_stopping_and_driving_round_on_unlikely_ground() -> None:
    """Before a wall on a wide road the model calls unlikely (path probability 0.2: a cell
    costs -log 0.2 = 1.6), the planner stops when a metre not driven costs less than a metre
    driven there (5 x 0.2 m = 1.0 a point) and drives round it when it costs more (10: 2.0)."""
    cal = camera()
    path = 0.2 * path_image(straight(), cal, width_m=8.0)
    cm = build_cost_map(path, scan(wall(12.0, -1.5, 1.5)), cal)
    stop = plan_path(cm, config=PlannerConfig(stop_cost_per_m=5.0))
    assert stop.stop_m is not None and stop.xy_vehicle_m[:, 0].max() < 12.0 - 0.9 + cm.grid.cell_m
    on = plan_path(cm, config=PlannerConfig(stop_cost_per_m=10.0))
    assert on.stop_m is None and on.clear and on.min_clearance_m >= 0.9
    assert abs(np.interp(12.0, on.xy_vehicle_m[:, 0], on.xy_vehicle_m[:, 1])) > 1.5 + 0.9 - 0.1


def test_the_planner_turns_the_way_it_is_told(lattice) -> None:
    cal = camera()
    a = np.linspace(0, np.pi / 2, 100)
    left_turn = np.vstack([straight(8.0), np.stack([8.0 + 10 * np.sin(a), 10 * (1 - np.cos(a))], 1)])
    cm = build_cost_map(path_image(left_turn, cal, 3.0), scan(np.zeros((0, 3))), cal)
    best = plan_path(cm, lattice=lattice)
    assert best.heading_rad[-1] > np.radians(45)  # it follows the path
    right = plan_path(cm, "right", lattice=lattice)
    assert right.heading_rad[-1] < -np.radians(45) and right.cost > best.cost
    dev = path_deviation(best.xy_vehicle_m, resample_polyline(left_turn, 0.2))
    assert dev[5.0] < 0.5 and dev[10.0] < 1.5
    assert np.isnan(path_deviation(best.xy_vehicle_m, straight(3.0))[5.0])


def test_exports_round_trip(tmp_path: Path) -> None:
    cal = camera()
    cm = build_cost_map(path_image(straight(), cal), scan(wall(14.0, 3.0, 4.0)), cal)
    pgm, yaml = save_ros_map(cm, tmp_path / "cm")
    data = pgm.read_bytes()
    header = data.split(b"\n", 4)
    w, h = (int(v) for v in header[2].split())
    img = np.frombuffer(header[4], np.uint8).reshape(h, w)
    X, Y = cm.shape
    assert (w, h) == (X, Y)
    # PGM row r, column c is cell (ix = c, iy = Y - 1 - r); occupancy = 1 - pixel / 255
    ixy = cm.cell_of(np.array([[14.05, 3.55]]))[0][0]
    assert img[Y - 1 - ixy[1], ixy[0]] == 0  # an obstacle cell: fully occupied
    assert (img[~cm.known.T[::-1]] == 205).all()
    text = yaml.read_text()
    for key in ("image: cm.pgm", "resolution: 0.2", "origin: [0.000000, -15.000000, 0.0]", "negate: 0",
                "occupied_thresh: 0.65", "free_thresh: 0.196"):
        assert key in text
    mesh = cost_map_mesh(cm)
    assert len(mesh.vertices) == X * Y and len(mesh.faces) == 2 * (X - 1) * (Y - 1)
    assert np.allclose(mesh.vertices[:, 2].reshape(X, Y), cm.cost * 0.15, atol=1e-5)
    assert mesh.visual.vertex_colors.shape == (X * Y, 4)
    assert (mesh.face_normals[:, 2] > 0).mean() > 0.99  # faces look up
    img = render_cost_map(cm, 2, trajectory_xy_m=straight(10.0), planned_xy_m=straight(20.0))
    assert img.shape == (2 * X, 2 * Y, 3) and img.dtype == np.uint8


def test_the_planner_stops_before_a_dead_end(lattice) -> None:
    cal = camera()
    side = wall(0.0, -2.0, 8.0)[:, [1, 0, 2]]  # a wall along x from -2 to 8 m at y = 0
    box = np.vstack([wall(8.0, -3.0, 3.0), side + [0, 2.5, 0], side - [0, 2.5, 0]])  # a dead end
    cm = build_cost_map(path_image(straight(), cal), scan(box), cal)
    p = plan_path(cm, lattice=lattice)
    assert p.clear and p.min_clearance_m >= 0.9
    assert p.stop_m is not None and 5.5 < p.stop_m < 8.0 - 0.9 + cm.grid.cell_m  # the wall sits in the 8.0-8.2 m cells
    assert p.xy_vehicle_m[:, 0].max() < 8.0 - 0.9 + cm.grid.cell_m and np.abs(p.xy_vehicle_m[:, 1]).max() < 0.5
    # boxed in: no step is clear
    boxed = build_cost_map(path_image(straight(), cal), scan(wall(0.5, -3.0, 3.0)), cal)
    q = plan_path(boxed, lattice=lattice)
    assert not q.clear and len(q.xy_vehicle_m) == 1


def test_the_lattice_has_no_u_turns(lattice) -> None:
    assert np.abs(lattice.heading_rad).max() <= np.radians(120.0) + 1e-6
    assert len(lattice.xy_m) > 1000 and lattice.cells.shape == lattice.heading_rad.shape
