"""Alignment scenarios on synthetic drives: partial recordings, revisits, pins, projection."""

from __future__ import annotations

import numpy as np
import pytest
from route_drives import curvy_route, drive_along

from navviz.errors import NavvizError
from navviz.route.align import Aligner, AlignSettings, Pin, align
from navviz.route.quality import alignment_quality


def test_recording_that_starts_late_and_ends_early() -> None:
    route = curvy_route(600.0, seed=1)
    xy, s_true, h_true = drive_along(route, 150.0, 450.0, seed=2)
    al = align(xy, route, settings=AlignSettings(free_start=True, free_end=True))
    q = alignment_quality(al.s_m, s_true, al.heading_rad, h_true)
    assert q.within_5m_pct >= 99.0 and q.heading_flipped_pct == 0.0, q.summary()
    # with fixed ends the first frames are dragged to the route's start: a real failure
    fixed = align(xy, route, settings=AlignSettings(free_start=False, free_end=False))
    assert alignment_quality(fixed.s_m, s_true, fixed.heading_rad, h_true).max_m > 50.0


def test_a_stretch_driven_twice_is_fixed_by_one_break_pin() -> None:
    route = curvy_route(400.0, seed=3)
    xy1, s1, h1 = drive_along(route, 0.0, 300.0, seed=4)
    xy2, s2, h2 = drive_along(route, 120.0, 400.0, seed=5)
    xy, s_true, h_true = np.concatenate([xy1, xy2]), np.concatenate([s1, s2]), np.concatenate([h1, h2])
    plain = align(xy, route)
    q_plain = alignment_quality(plain.s_m, s_true, plain.heading_rad, h_true)
    assert q_plain.within_5m_pct < 90.0  # monotone DTW cannot go back for the second pass
    j = int(np.argmin(np.abs(route.s_m - s2[0])))
    fixed = align(xy, route, pins=(Pin(len(xy1), j, "break"),))
    q = alignment_quality(fixed.s_m, s_true, fixed.heading_rad, h_true)
    assert q.within_5m_pct >= 99.0 and q.heading_flipped_pct == 0.0, q.summary()


def test_projection_gives_continuous_s_between_route_points() -> None:
    route = curvy_route(200.0, spacing_m=5.0, seed=6)
    xy, s_true, _ = drive_along(route, 0.0, 200.0, step_m=0.3, lateral_m=0.0, noise_m=0.0, seed=7)
    al = align(xy, route, settings=AlignSettings(free_start=False, free_end=False))
    on_straight = np.abs(np.gradient(np.unwrap(route.heading_rad)))[al.route_index] < 1e-9
    assert np.abs(al.s_m - s_true)[on_straight].max() < 1e-6  # exact on the route's straight stretches
    assert len(np.unique(np.round(al.s_m, 3))) > 3 * len(np.unique(al.route_index))


def test_aligner_re_solves_only_what_a_pin_changes() -> None:
    route = curvy_route(600.0, seed=8)
    xy, s_true, _ = drive_along(route, 0.0, 600.0, seed=9)
    n = len(xy)
    aligner = Aligner(xy, route, AlignSettings())
    base = aligner.solve()
    assert aligner.resolved_frames == n and len(aligner.changed_frames) == n
    j = int(base.route_index[n // 2]) + 2  # a deliberately wrong pin in the middle
    aligner.add_pin(Pin(n // 2, j))
    pinned = aligner.solve()
    assert pinned.route_index[n // 2] == j
    # both halves come from the stored forward / backward passes: no new DP
    assert aligner.resolved_frames == 0 and aligner.derived_frames == n - 1
    assert 0 < len(aligner.changed_frames) < n // 4  # only frames near the pin moved
    fresh = align(xy, route, pins=(Pin(n // 2, j),))
    assert abs(pinned.cost_m - fresh.cost_m) < 1e-6 * fresh.cost_m
    aligner.add_pin(Pin(n // 4, int(base.route_index[n // 4])))  # lands in the first half
    aligner.solve()
    assert aligner.resolved_frames < n // 4 + 1  # at most the rows between the two pins
    aligner.remove_pin(n // 4)
    again = aligner.solve()  # every block comes from the cache
    assert aligner.resolved_frames == 0 and aligner.derived_frames == 0
    np.testing.assert_array_equal(again.route_index, pinned.route_index)


def test_incremental_pins_equal_solving_from_scratch() -> None:
    """Random pin edits on one Aligner give the same optimum as a fresh solve each time."""
    rng = np.random.default_rng(12)
    route = curvy_route(300.0, seed=13)
    xy, _, _ = drive_along(route, 20.0, 280.0, seed=14)
    n, m = len(xy), len(route)
    aligner = Aligner(xy, route)
    base = aligner.solve()
    ways = {"dp": 0, "store": 0}
    for _ in range(25):
        f = int(rng.integers(0, n))
        if aligner.pins and rng.random() < 0.3:
            aligner.remove_pin(aligner.pins[int(rng.integers(len(aligner.pins)))].frame)
        else:
            j = int(np.clip(base.route_index[f] + rng.integers(-4, 5), 0, m - 1))
            try:
                aligner.add_pin(Pin(f, j))
            except NavvizError:
                continue  # crosses another pin
        got = aligner.solve()
        ways["dp"] += aligner.resolved_frames > 0
        ways["store"] += aligner.derived_frames > 0
        want = align(xy, route, pins=aligner.pins)
        assert abs(got.cost_m - want.cost_m) < 1e-6 * want.cost_m
    assert ways["store"] > 0  # the stored passes were used, and gave the exact answer


def test_conflicting_pins_are_user_errors() -> None:
    route = curvy_route(100.0, seed=10)
    xy, _, _ = drive_along(route, 0.0, 100.0, seed=11)
    aligner = Aligner(xy, route)
    aligner.add_pin(Pin(100, 30))
    with pytest.raises(NavvizError, match="backwards"):
        aligner.add_pin(Pin(150, 10))
    with pytest.raises(NavvizError, match="outside"):
        aligner.add_pin(Pin(10, 10_000))
    aligner.add_pin(Pin(150, 10, "break"))  # going back is what a break pin is for
    assert aligner.solve().route_index[150] == 10
