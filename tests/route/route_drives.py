"""Synthetic routes and drives for the route tests (no simulator needed)."""

from __future__ import annotations

import numpy as np

from navviz.route.points import RoutePoints


def curvy_route(length_m: float = 600.0, spacing_m: float = 2.0, seed: int = 0) -> RoutePoints:
    """A smooth random route with straight stretches and bends, (K, 2) metres."""
    rng = np.random.default_rng(seed)
    k = int(length_m / spacing_m) + 1
    turn = np.zeros(k)
    for c in rng.choice(np.arange(20, k - 20), size=max(1, k // 60), replace=False):
        turn[c:c + 8] += rng.choice([-1, 1]) * (np.pi / 2) / 8  # 90 deg bends over 16 m
    heading = np.cumsum(turn)
    step = np.stack([np.cos(heading), np.sin(heading)], 1) * spacing_m
    xy = np.concatenate([[[0.0, 0.0]], np.cumsum(step[:-1], 0)])
    s = np.arange(k) * spacing_m
    return RoutePoints(xy, xy.copy(), s, heading)


def drive_along(route: RoutePoints, s_from: float, s_to: float, step_m: float = 0.4, lateral_m: float = 1.0,
                noise_m: float = 0.3, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A drive along ``route`` from ``s_from`` to ``s_to`` with stops, a lateral offset and noise.

    Returns (xy (N, 2), true s (N,), true heading (N,)).
    """
    rng = np.random.default_rng(seed)
    n = int(abs(s_to - s_from) / step_m)
    speed = np.clip(1.0 + 0.8 * np.sin(np.arange(n) / 37.0), 0.0, None)  # stretches of standstill
    s = np.cumsum(speed)
    s = s_from + (s - s[0]) / (s[-1] - s[0]) * (s_to - s_from)
    x = np.interp(s, route.s_m, route.xy_m[:, 0])
    y = np.interp(s, route.s_m, route.xy_m[:, 1])
    h = np.unwrap(route.heading_rad)
    hd = np.interp(s, route.s_m, h)
    normal = np.stack([-np.sin(hd), np.cos(hd)], 1)
    xy = np.stack([x, y], 1) + lateral_m * normal + rng.normal(0, noise_m, (n, 2))
    return xy, s, hd
