"""A lattice planner on the cost map (beyond the paper, which says a planner "can be employed").

Candidates are kinematically feasible paths from the vehicle (origin, heading +x): a
chain of ``segments`` arcs of equal length, each of constant curvature from
``curvatures_1pm`` (|k| <= 1 / min turning radius), so heading is continuous and the
turning radius bounded. Each candidate is scored by its summed cost times the step,
``sum(cost(cell)) * step_m``, plus ``curvature_weight * sum(k^2) * step_m``; points off the
grid cost -log(p_unknown + eps). A candidate is *clear* when every point keeps
``clearance_m`` (half the vehicle width) from the nearest obstacle cell centre. The
direction ``straight`` / ``left`` / ``right`` keeps the candidates whose final heading
is within ``straight_max_rad`` of ahead, or turned by more than ``turn_min_rad``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from navviz.costmap.fusion import CostMap
from navviz.errors import NavvizError
from navviz.labels.trajectory import arc_length

Direction = Literal["straight", "left", "right"]
DIRECTIONS: tuple[Direction, ...] = ("straight", "left", "right")


def _default_curvatures() -> tuple[float, ...]:
    return tuple(float(k) for k in np.round(np.linspace(-0.2, 0.2, 13), 6))


@dataclass(frozen=True)
class PlannerConfig:
    """Settings of the arc-lattice planner."""

    length_m: float = 24.0  # length of every candidate
    segments: int = 3  # arcs per candidate
    curvatures_1pm: tuple[float, ...] = field(default_factory=_default_curvatures)  # per-arc curvature set
    step_m: float = 0.2  # sampling step along a candidate
    clearance_m: float = 0.9  # required distance from obstacle cells (half the vehicle width)
    curvature_weight: float = 2.0  # cost per metre per (1/m)^2 of curvature: prefers gentle paths
    straight_max_rad: float = np.radians(30.0)  # |final heading| for "straight"
    turn_min_rad: float = np.radians(45.0)  # final heading for "left" (+) / "right" (-)

    def __post_init__(self) -> None:
        if not (self.length_m > 0 and self.step_m > 0 and self.segments >= 1 and self.curvatures_1pm):
            raise NavvizError("PlannerConfig: length_m, step_m > 0, segments >= 1 and some curvatures are needed")
        if self.clearance_m < 0 or self.curvature_weight < 0:
            raise NavvizError("PlannerConfig: clearance_m and curvature_weight must be >= 0")


@dataclass(frozen=True)
class Lattice:
    """All candidates: ``xy_m: (C, n, 2)``, ``heading_rad: (C, n)``, ``curvature_1pm: (C, n)``."""

    xy_m: np.ndarray
    heading_rad: np.ndarray
    curvature_1pm: np.ndarray
    step_m: float


@dataclass(frozen=True)
class PlannedPath:
    """The chosen path: ``xy_vehicle_m: (n, 2)`` metres from the vehicle origin,
    ``heading_rad (n,)``, ``curvature_1pm (n,)``; ``cost`` its score, ``mean_cost`` per
    point, ``min_clearance_m`` to obstacle cells, ``clear`` whether it keeps the required
    clearance (False: no clear candidate existed, this one has the most clearance)."""

    xy_vehicle_m: np.ndarray
    heading_rad: np.ndarray
    curvature_1pm: np.ndarray
    cost: float
    mean_cost: float
    min_clearance_m: float
    clear: bool
    direction: Direction | None
    candidates: int


def build_lattice(config: PlannerConfig = PlannerConfig()) -> Lattice:
    """Every chain of ``segments`` constant-curvature arcs from the origin heading +x."""
    ks = np.asarray(config.curvatures_1pm, dtype=np.float64)
    n = int(round(config.length_m / config.step_m))
    combos = np.stack(np.meshgrid(*[ks] * config.segments, indexing="ij"), -1).reshape(-1, config.segments)
    seg = np.minimum((np.arange(n) * config.segments) // n, config.segments - 1)
    k = combos[:, seg]  # (C, n) curvature of each step
    heading = np.concatenate([np.zeros((len(k), 1)), np.cumsum(k * config.step_m, axis=1)], axis=1)
    mid = 0.5 * (heading[:, 1:] + heading[:, :-1])  # midpoint rule: exact enough at 0.2 m steps
    steps = np.stack([np.cos(mid), np.sin(mid)], -1) * config.step_m
    xy = np.concatenate([np.zeros((len(k), 1, 2)), np.cumsum(steps, axis=1)], axis=1)
    curv = np.concatenate([k[:, :1], k], axis=1)
    return Lattice(xy.astype(np.float32), heading.astype(np.float32), curv.astype(np.float32), config.step_m)


def direction_mask(final_heading_rad: np.ndarray, direction: Direction | None, config: PlannerConfig) -> np.ndarray:
    """(C,) bool: candidates whose final heading goes ``direction`` (all for None)."""
    h = np.asarray(final_heading_rad)
    if direction is None:
        return np.ones(h.shape, bool)
    if direction == "straight":
        return np.abs(h) <= config.straight_max_rad
    if direction == "left":
        return h >= config.turn_min_rad
    if direction == "right":
        return h <= -config.turn_min_rad
    raise NavvizError(f"direction: expected one of {DIRECTIONS} or None, got {direction!r}")


def plan_path(cost_map: CostMap, direction: Direction | None = None, config: PlannerConfig = PlannerConfig(),
              lattice: Lattice | None = None) -> PlannedPath:
    """The minimum-cost clear lattice path on ``cost_map`` going ``direction`` (any if None).

    ``lattice`` is ``build_lattice(config)`` when the caller keeps one (it is the same for
    every frame); otherwise it is built here.
    """
    lat = lattice if lattice is not None else build_lattice(config)
    ok_dir = direction_mask(lat.heading_rad[:, -1], direction, config)
    if not ok_dir.any():
        raise NavvizError(f"planner: no candidate turns {direction}; widen PlannerConfig.curvatures_1pm")
    xy, C = lat.xy_m[ok_dir], int(ok_dir.sum())
    ixy, inside = cost_map.cell_of(xy.reshape(-1, 2))
    p_off = np.float32(-np.log(cost_map.config.p_unknown + cost_map.config.eps))
    cost = np.where(inside, cost_map.cost[ixy[:, 0], ixy[:, 1]], p_off).reshape(C, -1)
    clear_m = np.where(inside, cost_map.obstacle_distance_m[ixy[:, 0], ixy[:, 1]], np.inf).reshape(C, -1)
    k = lat.curvature_1pm[ok_dir]
    score = (cost.sum(axis=1) + config.curvature_weight * (k**2).sum(axis=1)) * lat.step_m
    min_clear = clear_m.min(axis=1)
    is_clear = min_clear >= config.clearance_m
    best = int(np.argmin(np.where(is_clear, score, np.inf))) if is_clear.any() else int(np.argmax(min_clear))
    idx = np.nonzero(ok_dir)[0][best]
    return PlannedPath(
        xy_vehicle_m=lat.xy_m[idx].astype(np.float64), heading_rad=lat.heading_rad[idx].astype(np.float64),
        curvature_1pm=lat.curvature_1pm[idx].astype(np.float64), cost=float(score[best]),
        mean_cost=float(cost[best].mean()), min_clearance_m=float(min_clear[best]), clear=bool(is_clear[best]),
        direction=direction, candidates=C,
    )


def point_at_distance(xy_m: np.ndarray, distance_m: float) -> np.ndarray | None:
    """The point (2,) ``distance_m`` metres of arc length along ``xy_m: (n, 2)``; None if shorter."""
    s = arc_length(xy_m)
    if len(s) == 0 or s[-1] < distance_m - 1e-9:
        return None
    return np.array([np.interp(distance_m, s, xy_m[:, 0]), np.interp(distance_m, s, xy_m[:, 1])])


def path_deviation(planned_xy_m: np.ndarray, reference_xy_m: np.ndarray, at_m: tuple[float, ...] = (5.0, 10.0)
                   ) -> dict[float, float]:
    """Distance (m) between the two paths' points at equal arc length, for each of ``at_m``
    (NaN where either path is shorter)."""
    out = {}
    for d in at_m:
        a, b = point_at_distance(planned_xy_m, d), point_at_distance(reference_xy_m, d)
        out[d] = float("nan") if a is None or b is None else float(np.linalg.norm(a - b))
    return out
