"""The normalised trajectory likelihood: chance for a constant map, better only for a map that
puts its potential on the way the human went rather than the other ways, blind to what the
camera does not see."""

from __future__ import annotations

import math

import numpy as np
import pytest
from factories import tiny_calibration

from navviz.costmap import CostMapBuilder, CostMapConfig, GridConfig
from navviz.evaluate.likelihood import CHANCE_NLL, N_ARCS, arc_lattice, lattice_nll
from navviz.labels.trajectory import resample_polyline
from navviz.session import LaserScan

GRID = GridConfig(x_max_m=14.0, y_min_m=-10.0, y_max_m=10.0, cell_m=0.2)


def straight_ahead(length: float = 10.0) -> np.ndarray:
    return resample_polyline(np.array([[0.0, 0.0], [length, 0.0]]), GRID.cell_m)


def left_turn(radius: float = 6.0, length: float = 10.0) -> np.ndarray:
    s = np.arange(0.0, length + 1e-9, GRID.cell_m)
    return np.stack([radius * np.sin(s / radius), radius * (1 - np.cos(s / radius))], 1)


def painted(xy: np.ndarray, half_width_m: float = 1.0) -> np.ndarray:
    """A map with potential 1 within ``half_width_m`` of the polyline ``xy``, 0 elsewhere."""
    X, Y = GRID.shape
    cx = GRID.x_min_m + (np.arange(X) + 0.5) * GRID.cell_m
    cy = GRID.y_min_m + (np.arange(Y) + 0.5) * GRID.cell_m
    pts = np.stack(np.meshgrid(cx, cy, indexing="ij"), -1).reshape(-1, 2)
    d = np.min(np.linalg.norm(pts[:, None] - xy[None], axis=2), axis=1)
    return (d <= half_width_m).reshape(X, Y).astype(np.float32)


def test_the_lattice_is_arcs_of_the_trajectory_length() -> None:
    arcs = arc_lattice(10.0, 51)
    assert arcs.shape == (N_ARCS, 51, 2)
    steps = np.linalg.norm(np.diff(arcs, axis=1), axis=2).sum(axis=1)
    np.testing.assert_allclose(steps, 10.0, rtol=1e-3)
    np.testing.assert_allclose(arcs[N_ARCS // 2, :, 1], 0.0, atol=1e-12)  # the middle one is straight
    assert arcs[0, -1, 1] < -5.0 and arcs[-1, -1, 1] > 5.0  # right and left turns


@pytest.mark.parametrize("value", [0.0, 0.3, 1.0])
def test_a_constant_map_scores_exactly_chance(value: float) -> None:
    seen = np.ones(GRID.shape, bool)
    nll, k = lattice_nll(np.full(GRID.shape, value, np.float32), seen, straight_ahead(), GRID)
    assert k == N_ARCS and math.isclose(nll, CHANCE_NLL, rel_tol=1e-9)


def test_potential_on_the_way_taken_beats_chance_and_on_another_way_loses() -> None:
    seen = np.ones(GRID.shape, bool)
    turn, straight = left_turn(), straight_ahead()
    right = painted(turn)  # the junction's left branch, and the human turned left
    wrong = painted(straight)  # the map says straight on
    assert lattice_nll(right, seen, turn, GRID)[0] < CHANCE_NLL - 1.0
    assert lattice_nll(wrong, seen, turn, GRID)[0] > CHANCE_NLL + 1.0
    # a map that paints both branches cannot tell them apart: worse than the right one alone
    both = np.maximum(right, wrong)
    assert lattice_nll(right, seen, turn, GRID)[0] < lattice_nll(both, seen, turn, GRID)[0] < CHANCE_NLL


def test_cells_the_camera_does_not_see_never_count() -> None:
    rng = np.random.default_rng(0)
    seen = np.zeros(GRID.shape, bool)
    seen[GRID.cell_of(np.array([[3.0, 0.0]]))[0][0, 0]:, :] = True  # the view starts 3 m ahead
    pot = painted(left_turn())
    a = lattice_nll(pot, seen, left_turn(), GRID)
    blind = pot.copy()
    blind[~seen] = rng.uniform(0, 1, (~seen).sum())  # whatever fills the blind zone
    assert lattice_nll(blind, seen, left_turn(), GRID) == a
    nothing = np.zeros(GRID.shape, bool)
    nll, k = lattice_nll(pot, nothing, left_turn(), GRID)
    assert math.isnan(nll) and k == 0


def test_an_all_path_cost_map_of_the_real_builder_scores_chance() -> None:
    calib = tiny_calibration(64, 96)
    builder = CostMapBuilder(calib, CostMapConfig())
    empty = LaserScan(np.zeros((0, 3), np.float32), np.zeros(0, np.uint8), np.zeros(0, np.uint8))
    cm = builder.build(np.ones((64, 96), np.float32), empty)
    traj = resample_polyline(np.array([[0.0, 0.0], [12.0, 0.6]]), cm.grid.cell_m)
    nll, k = lattice_nll(cm.potential, builder.projection.visible, traj, cm.grid)
    assert 2 <= k <= N_ARCS and math.isclose(nll, math.log(k), rel_tol=1e-6)
    # the paper's unnormalised figure gives the same map about 0: "better" than any real model
    assert float(np.mean(cm.cost_at(traj))) < 0.01
