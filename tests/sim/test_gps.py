"""The low-cost GPS: its errors have the configured statistics; lat/lon round-trips."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from navviz.sim.gps import enu_to_lat_lon, lat_lon_to_enu, simulate_gps


def test_bias_and_noise_match_configured_sigmas():
    bias_sigma, noise_sigma, tau = 2.5, 0.5, 120.0
    rng = np.random.default_rng(1)
    t = np.arange(0.0, 200_000.0, 0.1)  # long enough for many bias time constants
    truth = np.stack([np.cos(t / 50.0) * 100, np.sin(t / 70.0) * 80], 1)
    fixes = simulate_gps(t, truth, 2.0, bias_sigma, tau, noise_sigma, rng)
    err = fixes.enu_m - np.stack([np.interp(fixes.stamp_s, t, truth[:, 0]), np.interp(fixes.stamp_s, t, truth[:, 1])], 1)
    assert abs(np.diff(fixes.stamp_s).mean() - 0.5) < 1e-9
    assert np.allclose(err.std(0), np.hypot(bias_sigma, noise_sigma), rtol=0.1)
    white = err - fixes.bias_m
    assert np.allclose(white.std(0), noise_sigma, rtol=0.03)
    # the bias drifts slowly: its correlation after one time constant is about exp(-1)
    lag = int(tau * 2.0)
    b = fixes.bias_m[:, 0]
    corr = np.corrcoef(b[:-lag], b[lag:])[0, 1]
    assert abs(corr - np.exp(-1)) < 0.1


@settings(max_examples=50, deadline=None)
@given(st.floats(-2000, 2000), st.floats(-2000, 2000), st.floats(-60, 60), st.floats(-179, 179))
def test_lat_lon_round_trip(x, y, lat0, lon0):
    enu = np.array([[x, y]])
    back = lat_lon_to_enu(enu_to_lat_lon(enu, (lat0, lon0)), (lat0, lon0))
    assert np.allclose(back, enu, atol=1e-6)
