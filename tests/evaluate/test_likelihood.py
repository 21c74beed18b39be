"""The normalised trajectory likelihood: chance for a constant map, better only for a map that
puts its potential where the human goes, blind to what the camera does not see."""

from __future__ import annotations

import math

import numpy as np
import pytest
from factories import tiny_calibration

from navviz.costmap import CostMapBuilder, CostMapConfig, GridConfig
from navviz.evaluate.likelihood import CHANCE_NLL, step_nll
from navviz.session import LaserScan

GRID = GridConfig(x_max_m=10.0, y_min_m=-5.0, y_max_m=5.0, cell_m=0.2)


def straight_ahead(x0: float = 1.0, x1: float = 9.0, y: float = 0.1) -> np.ndarray:
    x = np.arange(x0, x1, GRID.cell_m)
    return np.stack([x, np.full_like(x, y)], 1)


def lane(width_cells: int = 1) -> np.ndarray:
    pot = np.zeros(GRID.shape, np.float32)
    iy = GRID.cell_of(np.array([[0.0, 0.1]]))[0][0, 1]
    pot[:, iy - width_cells // 2: iy + width_cells // 2 + 1] = 1.0
    return pot


@pytest.mark.parametrize("value", [0.0, 0.3, 1.0])
def test_a_constant_map_scores_exactly_chance(value: float) -> None:
    seen = np.ones(GRID.shape, bool)
    got = step_nll(np.full(GRID.shape, value, np.float32), seen, straight_ahead(), GRID)
    assert math.isclose(got, CHANCE_NLL, rel_tol=1e-9)


def test_potential_where_the_human_goes_beats_chance_and_beside_it_loses() -> None:
    seen = np.ones(GRID.shape, bool)
    on = step_nll(lane(), seen, straight_ahead(), GRID)
    beside = step_nll(lane(), seen, straight_ahead(y=0.3), GRID)  # the cell beside the lane
    assert on < CHANCE_NLL - 0.5
    assert beside > CHANCE_NLL + 0.5


def test_cells_the_camera_does_not_see_never_count() -> None:
    rng = np.random.default_rng(0)
    seen = np.zeros(GRID.shape, bool)
    seen[GRID.cell_of(np.array([[5.0, 0.0]]))[0][0, 0]:, :] = True  # the view starts 5 m ahead
    pot = lane()
    a = step_nll(pot, seen, straight_ahead(), GRID)
    blind = pot.copy()
    blind[~seen] = rng.uniform(0, 1, (~seen).sum())  # whatever fills the blind zone
    assert step_nll(blind, seen, straight_ahead(), GRID) == a
    assert math.isnan(step_nll(pot, seen, straight_ahead(1.0, 4.5), GRID))  # no step in view


def test_an_all_path_cost_map_of_the_real_builder_scores_chance() -> None:
    calib = tiny_calibration(64, 96)
    builder = CostMapBuilder(calib, CostMapConfig())
    empty = LaserScan(np.zeros((0, 3), np.float32), np.zeros(0, np.uint8), np.zeros(0, np.uint8))
    cm = builder.build(np.ones((64, 96), np.float32), empty)
    x = np.arange(0.0, 12.0, cm.grid.cell_m)
    traj = np.stack([x, 0.05 * x], 1)
    got = step_nll(cm.potential, builder.projection.visible, traj, cm.grid)
    assert math.isclose(got, CHANCE_NLL, rel_tol=1e-6)
    # the paper's unnormalised figure gives the same map about 0: "better" than any real model
    assert float(np.mean(cm.cost_at(traj))) < 0.01
