"""The map and the hand-drawn route: imprecise by the configured amount, coarse, labelled."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.geometry import wrap_angle
from navviz.sim.mapdraw import draw_map, draw_route
from navviz.sim.paths import lane_path
from navviz.sim.routes import ROUTES


@pytest.fixture(scope="module")
def drawn(world):
    georef = draw_map(world)[1]
    path = lane_path(world.graph, ROUTES["test"].nodes)
    return path, georef


@pytest.mark.parametrize("error_m", [1.0, 2.0, 3.0])
def test_drawn_route_deviates_by_the_configured_amount(drawn, error_m):
    path, georef = drawn
    d = draw_route(path, 10.0, path.length_m - 10.0, georef, error_m, (5.0, 15.0), np.random.default_rng(3))
    xy = georef.px_to_world(d.route.points_px)
    assert np.allclose(xy, d.xy_m, atol=1e-6)
    dist = np.linalg.norm(xy[:, None] - path.xy_m[None], axis=2).min(1)
    rms = np.sqrt(np.mean(dist**2))
    assert 0.8 * error_m < rms < 1.05 * error_m
    assert dist.max() < 1.6 * error_m + 0.3
    spacing = np.diff(d.true_s_m)
    assert spacing[:-1].min() >= 5.0 - 1e-9 and spacing.max() <= 15.0 + 1e-9


def test_heading_labels_sit_on_straight_stretches(drawn):
    path, georef = drawn
    d = draw_route(path, 10.0, path.length_m - 10.0, georef, 2.0, (5.0, 15.0), np.random.default_rng(4))
    labels = d.route.heading_labels
    assert len(labels) >= 5
    for lab in labels:
        assert d.true_s_m[lab.end] - d.true_s_m[lab.start] >= 25.0
        _, h = path.at(d.true_s_m[lab.start : lab.end + 1])
        assert np.abs(wrap_angle(h - lab.heading_rad)).max() < np.radians(8)


def test_true_progress_maps_onto_the_drawn_route(drawn):
    path, georef = drawn
    d = draw_route(path, 10.0, path.length_m - 10.0, georef, 2.0, (5.0, 15.0), np.random.default_rng(5))
    s_true = np.linspace(10.0, path.length_m - 10.0, 500)
    s_drawn = d.drawn_s_of(s_true)
    assert np.all(np.diff(s_drawn) >= 0) and abs(s_drawn[-1] - d.drawn_s_m[-1]) < 1e-9
    on_drawn = np.stack([np.interp(s_drawn, d.drawn_s_m, d.xy_m[:, k]) for k in (0, 1)], 1)
    truth, _ = path.at(s_true)
    assert np.linalg.norm(on_drawn - truth, axis=1).max() < 1.6 * 2.0 + 1.5


def test_map_looks_like_a_web_map(world):
    img, georef = draw_map(world)
    assert img.dtype == np.uint8 and img.ndim == 3
    assert georef.metres_per_px == pytest.approx(0.5)
    colours = {tuple(c) for c in img.reshape(-1, 3)[:: 97]}
    assert (255, 255, 255) in colours and len(colours) >= 4
    # a road centre maps to a white pixel
    node = world.graph.nodes[(1, 1)]
    u, v = np.round(georef.world_to_px(node[None])[0]).astype(int)
    assert tuple(img[v, u]) == (255, 255, 255)
