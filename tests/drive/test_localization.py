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
