"""Route points: spacing, arc length, heading labels, pixel round trip."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.errors import NavvizError
from navviz.route import route_points
from navviz.session import DrawnRoute, Georef, HeadingLabel

GEOREF = Georef(np.array([[0.5, 0.0, -100.0], [0.0, -0.5, 100.0]]), (30.0, 120.0))


def test_spacing_arc_length_and_pixels() -> None:
    # 100 px east (50 m), then a slanted stretch of 60 x 80 px (50 m), in map pixels (v down)
    drawn = DrawnRoute(np.array([[10.0, 300.0], [110.0, 300.0], [170.0, 220.0]]), ())
    rp = route_points(drawn, GEOREF, spacing_m=3.0)
    assert rp.s_m[0] == 0.0 and rp.s_m[-1] == pytest.approx(100.0)
    assert np.all(np.diff(rp.s_m) <= 3.0 + 1e-9) and np.allclose(np.diff(rp.s_m), np.diff(rp.s_m)[0])
    steps = np.linalg.norm(np.diff(rp.xy_m, axis=0), axis=1)
    assert np.allclose(steps[rp.s_m[1:] <= 50.0], np.diff(rp.s_m)[0])  # chords equal arcs on straights
    np.testing.assert_allclose(GEOREF.px_to_world(rp.px), rp.xy_m, atol=1e-9)
    np.testing.assert_allclose(rp.xy_m[-1], GEOREF.px_to_world(drawn.points_px[-1:])[0])


def test_headings_from_labels_else_the_polyline() -> None:
    drawn = DrawnRoute(np.array([[10.0, 300.0], [110.0, 300.0], [170.0, 220.0]]), (HeadingLabel(0, 1, 0.05),))
    rp = route_points(drawn, GEOREF, spacing_m=2.0)
    first = rp.s_m < 50.0 - 1e-9
    assert np.allclose(rp.heading_rad[first], 0.05)  # the label's heading, not the drawn 0.0
    assert np.allclose(rp.heading_rad[~first], np.arctan2(80.0, 60.0))  # north-east in world (v up)


def test_bad_spacing_and_zero_length_route() -> None:
    with pytest.raises(NavvizError, match="spacing"):
        route_points(DrawnRoute(np.array([[0.0, 0.0], [1.0, 0.0]]), ()), GEOREF, spacing_m=0.0)
    with pytest.raises(NavvizError, match="zero length"):
        route_points(DrawnRoute(np.array([[5.0, 5.0], [5.0, 5.0]]), ()), GEOREF)
