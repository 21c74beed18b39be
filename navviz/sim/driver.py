"""Drivers: the ego's human-like driver and the traffic, stepped together in time.

Every vehicle follows a lane path. Its speed is the least of a cruise speed, a curvature
limit (slower in turns, braking ahead of them), a stop-in-time limit for anything in its
corridor ahead, and a junction rule: one vehicle at a time inside a junction zone, first
come first served (the ego asks first). The ego also wanders laterally in its lane (an
Ornstein-Uhlenbeck offset in arc length), like a person driving.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navviz.sim.paths import LanePath

JUNCTION_RADIUS_M = 10.0
ASK_AHEAD_M = 18.0
STOP_GAP_M = 3.0
BRAKE_MPS2 = 3.0
MAX_BRAKE_MPS2 = 8.0
LATERAL_ACCEL_MPS2 = 1.8


@dataclass
class Vehicle:
    """A vehicle on a lane path. ``s_m`` is the rear-axle arc length; the box is
    ``length_m x width_m`` with its centre ``centre_ahead_m`` ahead of the rear axle."""

    ident: int
    path: LanePath
    s_m: float
    cruise_mps: float
    length_m: float = 4.5
    width_m: float = 1.8
    centre_ahead_m: float = 1.4
    v_mps: float = 0.0
    lateral_m: float = 0.0  # left of the lane path, metres (the ego's wander)
    lateral_slope: float = 0.0  # d lateral / d s, turns the heading a little
    wander_m: float = 0.0  # the raw OU offset that ``lateral_m`` follows smoothly
    zones: list[tuple[int, float, float]] = field(default_factory=list)  # (junction id, s_in, s_out) of the front
    v_limit: np.ndarray | None = None

    @property
    def front_s(self) -> float:
        return self.s_m + self.centre_ahead_m + self.length_m / 2

    def pose(self) -> tuple[np.ndarray, float]:
        """Rear-axle (x, y) and yaw, lateral offset included."""
        xy, h = self.path.at(self.s_m)
        left = np.array([-np.sin(h), np.cos(h)])
        return xy + self.lateral_m * left, float(h + np.arctan(self.lateral_slope))

    def circles(self) -> np.ndarray:
        """(3, 2) centres of three 1 m circles covering the box (for corridor checks)."""
        xy, h = self.pose()
        d = np.array([np.cos(h), np.sin(h)])
        return xy + np.outer(self.centre_ahead_m + np.array([-1.5, 0.0, 1.5]) * self.length_m / 4.5, d)


def speed_limit_profile(path: LanePath, cruise_mps: float) -> np.ndarray:
    """(n,) speed limit along the path: lateral-acceleration limit in turns, braking before them."""
    v = np.minimum(cruise_mps, np.sqrt(LATERAL_ACCEL_MPS2 / np.maximum(np.abs(path.curvature), 1e-6)))
    ds = np.diff(path.s_m)
    for i in range(len(v) - 2, -1, -1):
        v[i] = min(v[i], np.sqrt(v[i + 1] ** 2 + 2 * 1.5 * ds[i]))
    return v


def junction_zones(path: LanePath, junction_xy: np.ndarray) -> list[tuple[int, float, float]]:
    """Where the path runs within JUNCTION_RADIUS_M of each junction: (id, s_in, s_out)."""
    out = []
    for j, p in enumerate(junction_xy):
        inside = np.linalg.norm(path.xy_m - p, axis=1) < JUNCTION_RADIUS_M
        if not inside.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], inside.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2]):
            out.append((j, float(path.s_m[a]), float(path.s_m[b - 1])))
    return sorted(out, key=lambda z: z[1])


def corridor_gap(v: Vehicle, others: np.ndarray, others_radius_m: float, lookahead_m: float) -> float:
    """Free distance ahead of ``v``'s front before its corridor meets one of ``others (n, 2)``."""
    if len(others) == 0:
        return np.inf
    s = v.front_s + np.arange(0.0, lookahead_m, 1.0)
    xy, _ = v.path.at(s)
    d = np.linalg.norm(xy[:, None, :] - others[None], axis=2).min(1)
    hit = np.flatnonzero(d < v.width_m / 2 + others_radius_m + 0.4)
    return float(s[hit[0]] - v.front_s - others_radius_m) if len(hit) else np.inf


class Traffic:
    """All vehicles (ego = index 0) and pedestrians, stepped with ``step(dt)``."""

    def __init__(self, vehicles: list[Vehicle], junction_xy: np.ndarray, pedestrians, rng: np.random.Generator,
                 wander_sigma_m: float, wander_length_m: float, wander_max_m: float) -> None:
        self.vehicles, self.pedestrians, self.rng = vehicles, pedestrians, rng
        self.holder: dict[int, tuple[int, float]] = {}  # junction id -> (vehicle ident, s_in of its pass)
        self.queue: dict[int, dict[int, tuple[float, float]]] = {}  # junction id -> {ident: (time asked, distance)}
        self.time_s = 0.0
        self.wander = (wander_sigma_m, wander_length_m, wander_max_m)
        for v in vehicles:
            v.zones = junction_zones(v.path, junction_xy)
            v.v_limit = speed_limit_profile(v.path, v.cruise_mps)
            v.v_mps = float(np.interp(v.s_m, v.path.s_m, v.v_limit))

    def _register(self) -> None:
        """Queue every vehicle that has come within ASK_AHEAD_M of a junction zone (first come, first served;
        vehicles arriving in the same step queue by distance)."""
        for v in self.vehicles:
            for j, s_in, s_out in v.zones:
                if v.s_m > s_out:
                    if self.holder.get(j) == (v.ident, s_in):
                        del self.holder[j]
                    continue
                if v.front_s < s_in - ASK_AHEAD_M:
                    break
                if self.holder.get(j) != (v.ident, s_in) and v.ident not in self.queue.setdefault(j, {}):
                    self.queue[j][v.ident] = (self.time_s, s_in - v.front_s)

    def _junction_gap(self, v: Vehicle) -> float:
        """Distance to a junction zone that ``v`` may not enter yet (inf if free or held by ``v``)."""
        gap = np.inf
        for j, s_in, s_out in v.zones:
            if v.s_m > s_out:
                continue
            if v.front_s < s_in - ASK_AHEAD_M:
                break
            holder, queue = self.holder.get(j), self.queue.get(j, {})
            if holder is None and queue and min(queue, key=lambda i: queue[i]) == v.ident:
                self.holder[j] = (v.ident, s_in)
                del queue[v.ident]
            elif self.holder.get(j) != (v.ident, s_in):
                gap = min(gap, s_in - v.front_s - 0.5)
        return gap

    def _step_vehicle(self, v: Vehicle, dt: float, circles: np.ndarray, owner: np.ndarray) -> None:
        pts = circles[owner != v.ident]
        gap = min(corridor_gap(v, pts, 1.0, max(15.0, 3.0 * v.v_mps + 10.0)), self._junction_gap(v))
        v_obst = np.sqrt(2 * BRAKE_MPS2 * max(gap - STOP_GAP_M, 0.0)) if np.isfinite(gap) else np.inf
        v_curve = float(np.interp(v.front_s, v.path.s_m, v.v_limit)) if v.v_limit is not None else v.cruise_mps
        v_here = float(np.interp(v.s_m, v.path.s_m, v.v_limit)) if v.v_limit is not None else v.cruise_mps
        target = min(v_curve, v_obst, v_here)
        if target >= v.v_mps:
            v.v_mps = min(target, v.v_mps + 1.5 * dt)
        else:
            v.v_mps = max(target, v.v_mps - MAX_BRAKE_MPS2 * dt, 0.0)
        ds = v.v_mps * dt
        v.s_m = min(v.s_m + ds, v.path.length_m)
        if v.ident == 0 and ds > 0:
            self._wander(v, ds)

    def _wander(self, v: Vehicle, ds: float) -> None:
        """OU offset in arc length, followed through a 6 m low-pass so the heading stays smooth."""
        sigma, length, cap = self.wander
        a = np.exp(-ds / length)
        v.wander_m = float(np.clip(a * v.wander_m + sigma * np.sqrt(1 - a * a) * self.rng.normal(), -cap, cap))
        new = v.lateral_m + (v.wander_m - v.lateral_m) * min(ds / 6.0, 1.0)
        v.lateral_slope = (new - v.lateral_m) / ds
        v.lateral_m = new

    def step(self, dt: float) -> None:
        """Advance everything by ``dt`` seconds (vehicles in order: the ego first)."""
        self._register()
        parts = [o.circles() for o in self.vehicles] + [p.xy_m()[None] for p in self.pedestrians]
        owner = np.concatenate([np.full(len(c), o.ident) for o, c in zip(self.vehicles, parts)] + [np.full(1, -1)] * len(self.pedestrians))
        circles = np.concatenate(parts)
        for v in self.vehicles:
            self._step_vehicle(v, dt, circles, owner)
        # traffic that reached the end of its route leaves the campus (frees its junction too)
        gone = {v.ident for v in self.vehicles[1:] if v.s_m >= v.path.length_m - 1.0}
        if gone:
            self.vehicles = [v for v in self.vehicles if v.ident not in gone]
            self.holder = {j: h for j, h in self.holder.items() if h[0] not in gone}
            for q in self.queue.values():
                for ident in gone & q.keys():
                    del q[ident]
        self.time_s += dt
        centres = np.array([o.pose()[0] for o in self.vehicles])
        for p in self.pedestrians:
            p.step(dt, centres)
