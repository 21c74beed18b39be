"""The GPS of a closed-loop run: each route of a benchmark draws its own bias, the same run the same one."""

from __future__ import annotations

import numpy as np

from navviz.drive import DriveConfig
from navviz.drive.localization import run_gps


def first_bias(**kw) -> np.ndarray:
    gps = run_gps(DriveConfig(gps_bias_m=5.0, gps_noise_m=0.0, max_s=10.0, **kw))
    return gps.fix(0.0, np.zeros(2))


def test_routes_and_worlds_draw_their_own_bias() -> None:
    routes = ["0,0;0,1;1,1", "1,1;2,1;2,0", "0,1;1,1;2,1", "2,0;2,1;2,2"]
    draws = np.array([first_bias(route=r, world_seed=w) for r in routes for w in (8, 9)])
    assert len({tuple(np.round(d, 6)) for d in draws}) == len(draws)  # no two runs share a bias
    # the spread of the draws is that of the stated bias (5 m per axis), not one vector for all
    assert 2.0 < float(np.std(draws)) < 9.0


def test_the_same_run_draws_the_same_bias() -> None:
    np.testing.assert_array_equal(first_bias(route="0,0;0,1;1,1", seed=3), first_bias(route="0,0;0,1;1,1", seed=3))
    assert not np.allclose(first_bias(route="0,0;0,1;1,1", seed=3), first_bias(route="0,0;0,1;1,1", seed=4))


def test_the_compass_errs_as_stated_and_each_run_draws_its_own() -> None:
    """The low-cost compass: a drifting bias of the stated sigma (drawn per route, apart from
    the GPS) plus white noise; no error at all when both sigmas are 0."""
    from navviz.drive.localization import run_compass

    def error_deg(**kw) -> np.ndarray:
        c = run_compass(DriveConfig(max_s=60.0, rate_hz=5.0, **kw))
        return np.degrees([c.heading(k, 0.5) - 0.5 for k in range(300)])

    routes = [f"{i},0;{i},1;{i + 1},1" for i in range(40)]
    first = np.array([error_deg(route=r, compass_bias_deg=4.0, compass_noise_deg=0.0)[0] for r in routes])
    assert 2.5 < float(np.std(first)) < 6.0  # the bias's stated 4 degrees
    e = error_deg(route=routes[0], compass_bias_deg=0.0, compass_noise_deg=1.5)
    assert 1.1 < float(np.std(e)) < 1.9 and abs(float(np.mean(e))) < 0.4
    assert not error_deg(route=routes[0], compass_bias_deg=0.0, compass_noise_deg=0.0).any()
    np.testing.assert_array_equal(error_deg(route=routes[1], seed=2), error_deg(route=routes[1], seed=2))
    # a bias drifts slowly: over one 60 s run (time constant 120 s) it moves less than it spreads
    drift = error_deg(route=routes[2], compass_bias_deg=4.0, compass_noise_deg=0.0)
    assert 0 < float(np.ptp(drift)) < 8.0
