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


def test_cost_map_is_painted_where_its_cells_lie_on_the_ground() -> None:
    """The default 3D view paints the cost map on the ground texture (column -> +x, row down
    -> +y, centred on the car): a costly cell at x 6..7 m, y 2..3 m lands on those pixels, the
    ground outside the grid keeps the map, and the cell colours are the cost-map stage's."""
    from navviz.costmap.export import cell_colours

    grid = GridConfig(x_min_m=0.0, x_max_m=10.0, y_min_m=-5.0, y_max_m=5.0, cell_m=1.0)
    cost = np.zeros(grid.shape)
    cost[6, 7] = 6.0  # x 6..7, y 2..3
    cm = cost_map(cost, grid)
    ground = np.full((40, 40, 3), 200, np.uint8)  # 20 m a side, 0.5 m a pixel
    out = scene.paint_cost_map(ground, cm, extent_m=20.0)
    colours = cell_colours(cm)
    # x 6..7 m -> columns (6 + 10) / 0.5 = 32..34; y 2..3 m -> rows 24..26
    assert (out[24:26, 32:34] == colours[6, 7]).all()
    assert (out[24:26, 30:32] == colours[5, 7]).all() and not (colours[5, 7] == colours[6, 7]).all()
    assert (out[:10] == 200).all() and (out[:, :20] == 200).all(), "behind the car and right of the grid: the map"
    assert (ground == 200).all(), "the map texture itself is left as it was"


def test_lines_are_painted_in_their_colour_along_their_points() -> None:
    ground = np.zeros((40, 40, 3), np.uint8)  # 20 m a side
    xy = np.array([[0.0, 4.0], [8.0, 4.0]])  # 8 m ahead, 4 m to the left
    out = scene.paint_lines(ground.copy(), [(xy, (255, 0, 0), 0.5), (None, (0, 255, 0), 0.5)], extent_m=20.0)
    row = int((4.0 + 10.0) / 0.5)
    assert (out[row, 22:34] == (255, 0, 0)).all(), "along the line, in its colour"
    assert out[row - 4].max() == 0 and out[:, :18].max() == 0, "nowhere else"
