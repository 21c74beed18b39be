"""Path to ground and laser casting, checked against cv2.projectPoints and by hand."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from costmap_world import camera, scan

from navviz.costmap import CostMapConfig, GridConfig, build_cost_map, cast_obstacles, path_to_ground
from navviz.errors import NavvizError
from navviz.geometry import invert_T
from navviz.session import Calibration


def _cv2_uv(points_vehicle: np.ndarray, cal: Calibration) -> np.ndarray:
    T = invert_T(cal.T_vehicle_camera)
    rvec, _ = cv2.Rodrigues(T[:3, :3])
    uv, _ = cv2.projectPoints(np.asarray(points_vehicle, np.float64), rvec, T[:3, 3], cal.K, cal.dist)
    return uv.reshape(-1, 2)


@pytest.mark.parametrize("dist", [None, np.array([-0.12, 0.03, 0.0005, -0.0005, 0.0])])
def test_the_warp_samples_each_cell_centre_where_cv2_projects_it(dist: np.ndarray | None) -> None:
    cal = camera(dist=dist)
    h, w = cal.image_hw
    grid = GridConfig(0.0, 30.0, -15.0, 15.0, 0.5)
    vv, uu = np.mgrid[0:h, 0:w].astype(np.float32)
    lay_u, seen = path_to_ground(uu, cal, grid, max_range_m=30.0)
    lay_v, _ = path_to_ground(vv, cal, grid, max_range_m=30.0)
    x, y = grid.centres()
    xx, yy = np.meshgrid(x, y, indexing="ij")
    cells = np.stack([xx[seen], yy[seen], np.zeros(seen.sum())], 1)
    want = _cv2_uv(cells, cal) - 0.5  # pixel index coordinates: pixel (v, u) has its centre at u + 0.5
    inner = (want[:, 0] > 0) & (want[:, 0] < w - 1) & (want[:, 1] > 0) & (want[:, 1] < h - 1)
    assert seen.sum() > 300 and inner.sum() > 300
    np.testing.assert_allclose(lay_u[seen][inner], want[inner, 0], atol=0.02)
    np.testing.assert_allclose(lay_v[seen][inner], want[inner, 1], atol=0.02)


@pytest.mark.parametrize("point_xy", [(6.3, 0.1), (12.3, -2.1), (17.7, 4.4)])
def test_a_ground_point_lands_in_its_cell(point_xy: tuple[float, float]) -> None:
    cal = camera()
    grid = GridConfig()
    # paint the image region of a 0.6 m square around the point, as cv2 projects it
    px, py = point_xy
    sq = np.array([[px - 0.3, py - 0.3, 0], [px + 0.3, py - 0.3, 0], [px + 0.3, py + 0.3, 0], [px - 0.3, py + 0.3, 0]])
    img = np.zeros(cal.image_hw, np.uint8)
    poly = np.round((_cv2_uv(sq, cal) - 0.5) * 16).astype(np.int32)
    cv2.fillPoly(img, [poly.reshape(-1, 1, 2)], 1, cv2.LINE_8, 4)
    layer, seen = path_to_ground(img.astype(np.float32), cal, grid)
    (ix, iy), = grid.cell_of(np.array([point_xy]))[0]
    assert seen[ix, iy] and layer[ix, iy] > 0.5 and layer[ix, iy] == layer.max()
    # the painted square lands around the point: its weighted centre is within a cell
    # laterally and within one image row's ground depth along x
    x, y = grid.centres()
    wsum = layer.sum()
    cx, cy = (layer * x[:, None]).sum() / wsum, (layer * y[None, :]).sum() / wsum
    assert abs(cy - py) < grid.cell_m
    assert abs(cx - px) < px**2 / (cal.K[1, 1] * 1.6)


def test_obstacle_band_casts_inside_and_ignores_outside() -> None:
    grid = GridConfig()
    pts = np.array([[10.05, 2.05, 1.0],    # inside the band: cast
                    [12.05, -3.05, 2.6],  # above the band (a tree canopy): ignored
                    [8.05, 0.05, 0.05],   # ground: ignored
                    [40.0, 0.0, 1.0]])    # off the grid: ignored
    counts = cast_obstacles(pts, grid, 0.2, 2.0)
    assert counts.sum() == 1
    (ix, iy), = grid.cell_of(pts[:1, :2])[0]
    assert counts[ix, iy] == 1
    cm = build_cost_map(np.zeros(camera().image_hw, np.float32), scan(pts), camera())
    assert cm.obstacle_layer.sum() == 1 and cm.obstacle_layer[ix, iy]
    assert cm.potential[ix, iy] == 0.0 and cm.cost[ix, iy] == pytest.approx(-np.log(1e-3), rel=1e-4)
    (jx, jy), = grid.cell_of(pts[1:2, :2])[0]
    assert not cm.obstacle_layer[jx, jy]


def test_unknown_space_is_not_free_space() -> None:
    cal = camera()
    cm = build_cost_map(np.zeros(cal.image_hw, np.float32), scan(np.zeros((0, 3))), cal)
    grid = cm.grid
    behind_side = grid.cell_of(np.array([[2.0, 12.0]]))[0][0]   # beside the vehicle: the camera cannot see it
    seen_road = grid.cell_of(np.array([[15.0, 0.0]]))[0][0]     # ahead, seen, no path predicted there
    assert not cm.known[tuple(behind_side)] and cm.potential[tuple(behind_side)] == pytest.approx(0.5)
    assert cm.known[tuple(seen_road)] and cm.potential[tuple(seen_road)] == pytest.approx(0.0)
    # off the grid is unknown too
    assert cm.potential_at(np.array([[50.0, 0.0]]))[0] == pytest.approx(0.5)


def test_configs_are_validated() -> None:
    with pytest.raises(NavvizError):
        GridConfig(cell_m=0)
    with pytest.raises(NavvizError):
        GridConfig(x_min_m=5.0, x_max_m=5.0)
    with pytest.raises(NavvizError):
        CostMapConfig(obstacle_min_z_m=2.0, obstacle_max_z_m=0.5)
    with pytest.raises(NavvizError):
        CostMapConfig(p_unknown=1.5)
    with pytest.raises(NavvizError):
        build_cost_map(np.zeros((10, 10), np.float32), scan(np.zeros((0, 3))), camera())
