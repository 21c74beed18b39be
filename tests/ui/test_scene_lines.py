"""The 3D polylines ride on the cost map's height field (issue 21, item 7: they lay at
z ~ 0, so every costly cell hid them, and with the cost map on they did not show)."""

from __future__ import annotations

import numpy as np

from navviz.costmap import CostMap, CostMapConfig, GridConfig
from navviz.ui.panels import scene


def cost_map(cost: np.ndarray, grid: GridConfig) -> CostMap:
    p = np.exp(-cost).astype(np.float32)
    known = np.ones(cost.shape, bool)
    return CostMap(grid, p, cost.astype(np.float32), p, np.zeros(cost.shape, bool), known,
                   np.full(cost.shape, np.inf, np.float32), CostMapConfig(grid=grid))


def test_line_heights_clear_the_highest_cell_around_each_point() -> None:
    grid = GridConfig(x_min_m=0.0, x_max_m=10.0, y_min_m=-5.0, y_max_m=5.0, cell_m=1.0)
    cost = np.zeros(grid.shape)
    cost[5, 5] = 4.0  # one costly cell at x 5..6, y 0..1
    cm = cost_map(cost, grid)
    xy = np.array([[5.5, 0.5], [4.5, 1.5], [1.5, -3.5], [20.0, 0.0]])  # on it, beside it, far from it, off the grid
    z = scene.surface_z(xy, cm, lift_m=0.1)
    top = 4.0 * scene.HEIGHT_M_PER_COST
    np.testing.assert_allclose(z, [top + 0.1, top + 0.1, 0.1, 0.1])
    drawn_top = scene.seams.cost_map_cells(cm, scene.HEIGHT_M_PER_COST)[0][:, 2].max()
    assert z[0] > drawn_top, "above the drawn height field"


def test_segments_carry_per_point_heights() -> None:
    xy = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    seg = scene._segments(xy, np.array([0.1, 0.5, 0.9]), n=4)
    assert seg.shape == (4, 2, 3)
    np.testing.assert_allclose(seg[0], [[0, 0, 0.1], [1, 0, 0.5]], atol=1e-6)
    np.testing.assert_allclose(seg[1], [[1, 0, 0.5], [2, 0, 0.9]], atol=1e-6)
    np.testing.assert_allclose(seg[3], [[2, 0, 0.9], [2, 0, 0.9]], atol=1e-6)  # padding: zero length at the end
