"""The trivial baselines are predictors: all_path says path everywhere, blank_instruction does not
hear the instruction, lane_keep paints the road under the vehicle from the map crop."""

from __future__ import annotations

import numpy as np
import torch
from factories import tiny_calibration

from navviz.labels import pixel_ground_xy
from navviz.model import GeneratorConfig, Predictor, build_generator
from navviz.model.baselines import AllPath, BlankInstruction, LaneKeep, trivial_predictors
from navviz.route import InstructionConfig, InstructionRenderer, route_points
from navviz.session import DrawnRoute, Georef, HeadingLabel

GEOREF = Georef(np.array([[0.25, 0.0, -50.0], [0.0, -0.25, 50.0]]), (30.0, 120.0))


def north_road_map() -> np.ndarray:
    """100 m square web-style map with one 8 m wide road north-south at x = 0."""
    m = np.full((400, 400, 3), (238, 234, 226), np.uint8)
    m[:, 184:216] = 255
    return m


def test_all_path_is_path_everywhere() -> None:
    img = np.zeros((20, 30, 3), np.uint8)
    out = AllPath().predict_batch([img, img], [img, img])
    assert out.shape == (2, 20, 30) and (out == 1.0).all()


def test_blank_instruction_does_not_depend_on_the_instruction() -> None:
    torch.manual_seed(0)
    net = Predictor(build_generator(GeneratorConfig((32, 64), ngf=4, depth=5)))
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (64, 96, 3), dtype=np.uint8)
    a, b = (rng.integers(0, 255, (256, 256, 3), dtype=np.uint8) for _ in range(2))
    blank = BlankInstruction(net)
    pa, pb = blank.predict(image, a), blank.predict(image, b)
    np.testing.assert_array_equal(pa, pb)
    grey = np.full((256, 256, 3), InstructionConfig().outside_rgb, np.uint8)
    np.testing.assert_allclose(pa, net.predict(image, grey), atol=1e-6)
    assert not np.allclose(net.predict(image, a), net.predict(image, b))  # the model itself does listen
    np.testing.assert_allclose(blank.predict_batch([image, image], [a, b])[1], pa, atol=1e-6)


def test_lane_keep_paints_the_road_under_the_vehicle() -> None:
    calib = tiny_calibration(64, 96)
    cfg = InstructionConfig()
    drawn = DrawnRoute(GEOREF.world_to_px(np.array([[1.0, -45.0], [1.0, 45.0]])), (HeadingLabel(0, 1, np.pi / 2),))
    renderer = InstructionRenderer(north_road_map(), GEOREF, route_points(drawn, GEOREF, 2.0), cfg)
    inst = renderer.render(np.array([0.0, -30.0]), np.pi / 2, 15.0).image  # on the road, facing north
    pred = LaneKeep(calib, cfg).predict(np.zeros((64, 96, 3), np.uint8), inst) > 0.5
    xy, _, hit = pixel_ground_xy(calib)
    ahead = hit & (xy[..., 0] > 2.0) & (xy[..., 0] < 15.0)
    on_road = ahead & (np.abs(xy[..., 1]) < 3.5)
    off_road = ahead & (np.abs(xy[..., 1]) > 4.5)
    assert on_road.sum() > 100 and off_road.sum() > 100
    assert pred[on_road].mean() > 0.98  # the route line and the vehicle mark do not cut the road
    assert pred[off_road].mean() < 0.02
    assert not pred[hit & (xy[..., 0] > 17.0)].any()  # beyond the crop nothing is known
    names = trivial_predictors(None, calib, cfg)
    assert sorted(names) == ["all_path", "blank_instruction", "lane_keep"]
