"""The future trajectory read from a window of poses equals the one read from every pose."""

from __future__ import annotations

import numpy as np
import pytest

import navviz.labels.trajectory as T


def _drive(n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(0)
    stamps = np.cumsum(rng.uniform(0.05, 0.15, n))
    yaw = (np.cumsum(rng.normal(0.0, 0.05, n)) + np.pi) % (2 * np.pi) - np.pi  # wraps many times
    step = rng.uniform(0.0, 1.0, n)
    step[500:600] = 0.0  # a stop
    xy = np.cumsum(np.stack([step * np.cos(yaw), step * np.sin(yaw)], 1), 0)
    return stamps, np.column_stack([xy, np.zeros(n), yaw])


@pytest.mark.parametrize("k, dt", [(0, -1.0), (0, 0.0), (10, 0.01), (550, 0.0), (1500, 0.03), (-5, 0.01),
                                   (-1, 0.0), (-1, 3.0)])
@pytest.mark.parametrize("distance_m, spacing_m", [(30.0, None), (5.0, 0.2), (10.0, 0.2)])
def test_window_gives_the_full_result(monkeypatch, k, dt, distance_m, spacing_m) -> None:
    stamps, poses = _drive()
    t0 = float(stamps[k] + dt)
    got = T.future_trajectory_from_poses(stamps, poses, t0, distance_m, spacing_m)
    monkeypatch.setattr(T, "_window", lambda ps, P, t, d: (ps, P))  # every pose
    full = T.future_trajectory_from_poses(stamps, poses, t0, distance_m, spacing_m)
    assert got.shape == full.shape and len(got) >= 1
    np.testing.assert_allclose(got, full, atol=1e-9)
