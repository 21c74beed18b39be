"""A route "drawn by hand" from the driven path, for drives that come without one.

A person tracing a drive on a web map clicks a point every ``spacing_m`` (5-15 m, more
where the road bends: the straight chord between clicks cuts corners) and misses the lane
by a smooth lateral error of about ``noise_m`` RMS (long waves, as in the simulator's route
drawing). ``noise_m = 0`` gives the driven path sampled coarsely.
"""

from __future__ import annotations

import numpy as np

from navviz.errors import NavvizError


def _arclength(xy: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])


def smooth_lateral_error(s_m: np.ndarray, rms_m: float, rng: np.random.Generator) -> np.ndarray:
    """(n,) a smooth error along ``s_m``: four random long waves (40-160 m) scaled to ``rms_m``,
    clipped at 1.6 rms."""
    e = np.zeros_like(s_m)
    for _ in range(4):
        wavelength = rng.uniform(40.0, 160.0)
        e += rng.normal() * np.sin(2 * np.pi * s_m / wavelength + rng.uniform(0, 2 * np.pi))
    e /= np.sqrt(np.mean(e**2)) + 1e-9
    return np.clip(rms_m * e, -1.6 * rms_m, 1.6 * rms_m)


def route_from_trajectory(xy_m: np.ndarray, noise_m: float, rng: np.random.Generator,
                          spacing_m: tuple[float, float] = (5.0, 15.0)) -> np.ndarray:
    """(K, 2) hand-drawn route points along the driven path ``xy_m (N, 2)`` (see the module doc)."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    if not noise_m >= 0:
        raise NavvizError(f"--noise must be >= 0 m, got {noise_m}")
    s = _arclength(xy)
    if len(xy) < 2 or s[-1] < 1.0:
        raise NavvizError(f"the drive covers {s[-1] if len(s) else 0.0:.1f} m: too short to draw a route along")
    keep = np.concatenate([[True], np.diff(s) > 1e-6])
    xy, s = xy[keep], s[keep]
    heading = np.unwrap(np.arctan2(*np.gradient(xy, axis=0)[:, ::-1].T))
    clicks = [0.0]
    while clicks[-1] < s[-1]:
        turn = abs(np.interp(clicks[-1] + 10.0, s, heading) - np.interp(clicks[-1], s, heading))
        step = rng.uniform(*spacing_m) / (1.0 + 3.0 * min(turn, np.pi / 2))  # denser in bends
        clicks.append(min(clicks[-1] + max(step, 2.0), float(s[-1])))
    c = np.asarray(clicks)
    pts = np.stack([np.interp(c, s, xy[:, 0]), np.interp(c, s, xy[:, 1])], 1)
    h = np.interp(c, s, heading)
    off = smooth_lateral_error(c, noise_m, rng) if noise_m > 0 else np.zeros_like(c)
    return pts + off[:, None] * np.stack([-np.sin(h), np.cos(h)], 1)
