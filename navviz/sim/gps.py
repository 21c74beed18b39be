"""The low-cost GPS: a slowly drifting bias plus white noise, at its own rate.

The bias is an Ornstein-Uhlenbeck process per axis (stationary standard deviation
``bias_sigma_m``, time constant ``bias_tau_s``), so fixes wander by metres over minutes the
way a consumer receiver does. ENU <-> WGS84 goes through ``navviz.maps.geodesy`` (pyproj,
a transverse Mercator at the georef origin); its two shortcuts are re-exported here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.maps.geodesy import enu_to_lat_lon, lat_lon_to_enu

__all__ = ["GpsFixes", "enu_to_lat_lon", "lat_lon_to_enu", "ou_bias", "simulate_gps"]

@dataclass(frozen=True)
class GpsFixes:
    """``stamp_s (G,)``, ``enu_m (G, 2)`` measured fixes, ``bias_m (G, 2)`` the drifting part."""

    stamp_s: np.ndarray
    enu_m: np.ndarray
    bias_m: np.ndarray


def ou_bias(n: int, dt_s: float, sigma_m: float, tau_s: float, rng: np.random.Generator) -> np.ndarray:
    """(n, 2) stationary OU process sampled every ``dt_s`` seconds."""
    a = np.exp(-dt_s / tau_s)
    q = sigma_m * np.sqrt(1.0 - a * a)
    out = np.empty((n, 2))
    b = rng.normal(0.0, sigma_m, 2)
    for k in range(n):
        out[k] = b
        b = a * b + q * rng.normal(0.0, 1.0, 2)
    return out


def simulate_gps(stamp_s: np.ndarray, truth_xy_m: np.ndarray, rate_hz: float, bias_sigma_m: float, bias_tau_s: float,
                 noise_sigma_m: float, rng: np.random.Generator) -> GpsFixes:
    """Fixes at ``rate_hz`` over the span of ``stamp_s (N,)`` of a true track ``truth_xy_m (N, 2)``."""
    t = np.arange(stamp_s[0], stamp_s[-1] + 1e-9, 1.0 / rate_hz)
    truth = np.stack([np.interp(t, stamp_s, truth_xy_m[:, 0]), np.interp(t, stamp_s, truth_xy_m[:, 1])], 1)
    bias = ou_bias(len(t), 1.0 / rate_hz, bias_sigma_m, bias_tau_s, rng)
    return GpsFixes(t, truth + bias + rng.normal(0.0, noise_sigma_m, truth.shape), bias)
