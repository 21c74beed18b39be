"""What the vehicle knows of where it is, without precise localization: a low-cost GPS fix
(drifting bias plus noise, at its own rate), the heading of a low-cost compass (the same kind
of error, in degrees), and its progress along the route, estimated online from the fixes, its
own speed and the route (no alignment of a whole drive).

The biases are the simulator's own OU process (``navviz.sim.gps.ou_bias``), drawn once per run.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from navviz.drive.config import DriveConfig
from navviz.labels.geometric import nearest_on_polyline
from navviz.route.points import RoutePoints
from navviz.sim.gps import ou_bias


class OnlineGps:
    """Fixes of a true track as the vehicle drives it: ``fix(t, true_xy)`` returns a new fix
    when one is due (every 1 / rate_hz seconds), else None."""

    def __init__(self, bias_sigma_m: float, noise_sigma_m: float, rate_hz: float, tau_s: float, max_s: float,
                 rng: np.random.Generator) -> None:
        n = int(np.ceil(max_s * rate_hz)) + 2
        self.bias_m = ou_bias(n, 1.0 / rate_hz, bias_sigma_m, tau_s, rng) if bias_sigma_m > 0 else np.zeros((n, 2))
        self.noise_m = rng.normal(0.0, noise_sigma_m, (n, 2)) if noise_sigma_m > 0 else np.zeros((n, 2))
        self.period_s, self.count = 1.0 / rate_hz, 0

    def fix(self, t_s: float, true_xy_m: np.ndarray) -> np.ndarray | None:
        """The fix (2,) ENU metres due at ``t_s``, or None between fixes."""
        if t_s + 1e-9 < self.count * self.period_s or self.count >= len(self.bias_m):
            return None
        k = self.count
        self.count += 1
        return np.asarray(true_xy_m, float) + self.bias_m[k] + self.noise_m[k]


def run_gps(config: DriveConfig) -> OnlineGps:
    """The GPS of a run, its bias and noise drawn for this (seed, world, route): the runs of a
    benchmark each draw their own bias from the stated distribution. (Drawn from the seed
    alone, every route of a bench had the same bias vector: at seed 0 and 5 m, 12.5 m west,
    a 2.5-sigma draw, for every run.)"""
    rng = np.random.default_rng([config.seed, config.world_seed, zlib.crc32(config.route.encode()), 17])
    return OnlineGps(config.gps_bias_m, config.gps_noise_m, config.gps_rate_hz, config.gps_tau_s, config.max_s, rng)


class OnlineCompass:
    """Headings of a low-cost compass / IMU: ``heading(k, true_yaw)`` at control step ``k`` is the
    true yaw plus a drifting bias (OU, stationary sigma ``bias_sigma_deg``, time constant
    ``tau_s``) and white noise (``noise_sigma_deg``), radians."""

    def __init__(self, bias_sigma_deg: float, noise_sigma_deg: float, dt_s: float, tau_s: float, max_s: float,
                 rng: np.random.Generator) -> None:
        n = int(np.ceil(max_s / dt_s)) + 2
        bias = ou_bias(n, dt_s, bias_sigma_deg, tau_s, rng)[:, 0] if bias_sigma_deg > 0 else np.zeros(n)
        noise = rng.normal(0.0, noise_sigma_deg, n) if noise_sigma_deg > 0 else np.zeros(n)
        self.error_rad = np.radians(bias + noise)

    def heading(self, k: int, true_yaw_rad: float) -> float:
        return float(true_yaw_rad + self.error_rad[min(max(k, 0), len(self.error_rad) - 1)])


def run_compass(config: DriveConfig) -> OnlineCompass:
    """The compass of a run, drawn for this (seed, world, route) apart from its GPS."""
    rng = np.random.default_rng([config.seed, config.world_seed, zlib.crc32(config.route.encode()), 29])
    return OnlineCompass(config.compass_bias_deg, config.compass_noise_deg, config.dt_s, config.gps_tau_s,
                         config.max_s, rng)


@dataclass
class ProgressTracker:
    """Arc length along the drawn route, tracked online: odometry (speed x time) predicts it,
    each GPS fix corrects it towards the fix's nearest route point within a window around the
    estimate (so a revisit or a loop cannot make it jump), with gain ``gain``."""

    route: RoutePoints
    s_m: float = 0.0
    gain: float = 0.3
    back_m: float = 10.0
    ahead_m: float = 25.0
    position_xy_m: np.ndarray | None = None  # last fix advanced by odometry along the route heading

    def predict(self, ds_m: float) -> None:
        """Advance by the distance driven since the last step (odometry)."""
        self.s_m = min(self.s_m + ds_m, self.route.length_m)
        if self.position_xy_m is not None:
            self.position_xy_m = self.position_xy_m + ds_m * self._unit(self.heading_rad)

    def correct(self, fix_xy_m: np.ndarray) -> None:
        """Blend in a GPS fix: the estimate moves ``gain`` of the way to the fix's route point."""
        _, s_fix = nearest_on_polyline(self.route.xy_m, fix_xy_m, self.s_m - self.back_m, self.s_m + self.ahead_m)
        self.s_m = float(np.clip(self.s_m + self.gain * (s_fix - self.s_m), 0.0, self.route.length_m))
        self.position_xy_m = np.asarray(fix_xy_m, float).copy()

    def reset(self, fix_xy_m: np.ndarray, window_m: float = 60.0) -> None:
        """Re-find the route point of a fix (at the start, and after an intervention)."""
        _, s = nearest_on_polyline(self.route.xy_m, fix_xy_m, self.s_m - window_m, self.s_m + window_m)
        self.s_m, self.position_xy_m = s, np.asarray(fix_xy_m, float).copy()

    @property
    def heading_rad(self) -> float:
        """Route heading at the estimate (the instruction is turned to it)."""
        rp = self.route
        k = int(np.clip(np.searchsorted(rp.s_m, self.s_m, side="right") - 1, 0, len(rp) - 1))
        return float(rp.heading_rad[k])

    @staticmethod
    def _unit(h: float) -> np.ndarray:
        return np.array([np.cos(h), np.sin(h)])
