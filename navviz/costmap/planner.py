"""A lattice planner on the cost map (beyond the paper, which says a planner "can be employed").

Candidates are kinematically feasible paths from the vehicle (origin, heading +x): a
chain of ``segments`` arcs of equal length, each of constant curvature from
``curvatures_1pm`` (|k| <= 1 / min turning radius), so heading is continuous and the
turning radius bounded. A point is *blocked* when it is nearer than ``clearance_m``
(half the vehicle width) to an obstacle cell centre; a candidate is driven only up to
its first blocked point (the vehicle stops there) and the rest of its length costs
``stop_cost_per_m``. Score = ``(sum of cell costs over the driven points + stop points *
stop_cost_per_m * step_m + curvature_weight * sum(k^2)) * step_m``; points off the grid
cost -log(p_unknown + eps). So the planner follows the cheap path, swerves around an
obstacle where the cost map leaves room, and otherwise stops before it rather than
turn into ground the map says is not the way. The direction ``straight`` / ``left`` /
``right`` keeps the candidates whose final heading is within ``straight_max_rad`` of
ahead, or turned by more than ``turn_min_rad``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navviz.costmap.fusion import CostMap
from navviz.costmap.grid import GridConfig
from navviz.directions import DIRECTIONS, Direction
from navviz.errors import NavvizError
from navviz.labels.trajectory import arc_length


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
    stop_cost_per_m: float = 5.0  # cost of each metre not driven after a stop (cell cost e^-1 ground per point)
    straight_max_rad: float = np.radians(30.0)  # |final heading| for "straight"
    turn_min_rad: float = np.radians(45.0)  # final heading for "left" (+) / "right" (-)
    max_heading_rad: float = np.radians(120.0)  # no candidate turns further (no U-turns or circles)

    def __post_init__(self) -> None:
        if not (self.length_m > 0 and self.step_m > 0 and self.segments >= 1 and self.curvatures_1pm):
            raise NavvizError("PlannerConfig: length_m, step_m > 0, segments >= 1 and some curvatures are needed")
        if self.clearance_m < 0 or self.curvature_weight < 0 or self.stop_cost_per_m < 0:
            raise NavvizError("PlannerConfig: clearance_m, curvature_weight and stop_cost_per_m must be >= 0")


@dataclass(frozen=True)
class Lattice:
    """All candidates: ``xy_m: (C, n, 2)``, ``heading_rad: (C, n)``, ``curvature_1pm: (C, n)``,
    ``curvature_sq_sum: (C,)`` sum of k^2 over the points; with ``grid``, also each point's
    flat cell index ``cells: (C, n) int32`` (X * Y, one past the last cell, off the grid)."""

    xy_m: np.ndarray
    heading_rad: np.ndarray
    curvature_1pm: np.ndarray
    curvature_sq_sum: np.ndarray
    step_m: float
    grid: GridConfig | None = None
    cells: np.ndarray | None = None


@dataclass(frozen=True)
class PlannedPath:
    """The chosen path, up to where it stops: ``xy_vehicle_m: (n, 2)`` metres from the
    vehicle origin, ``heading_rad (n,)``, ``curvature_1pm (n,)``; ``cost`` its score,
    ``mean_cost`` per driven point, ``min_clearance_m`` of the driven points to obstacle
    cells, ``clear`` whether they keep the required clearance (False only when the
    vehicle is already too close), ``stop_m`` the arc length where it stops before an
    obstacle (None: it runs its full length)."""

    xy_vehicle_m: np.ndarray
    heading_rad: np.ndarray
    curvature_1pm: np.ndarray
    cost: float
    mean_cost: float
    min_clearance_m: float
    clear: bool
    direction: Direction | None
    candidates: int
    stop_m: float | None = None


def flat_cells(grid: GridConfig, xy_m: np.ndarray) -> np.ndarray:
    """Flat cell index ``ix * Y + iy`` of points ``(..., 2)``, int32; X * Y off the grid."""
    ixy, inside = grid.cell_of(xy_m.reshape(-1, 2))
    X, Y = grid.shape
    flat = np.where(inside, ixy[:, 0] * Y + ixy[:, 1], X * Y)
    return flat.reshape(xy_m.shape[:-1]).astype(np.int32)


def build_lattice(config: PlannerConfig = PlannerConfig(), grid: GridConfig | None = None) -> Lattice:
    """Every chain of ``segments`` constant-curvature arcs from the origin heading +x; with
    ``grid`` (the cost maps' grid), the cells they cross are indexed once here."""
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
    xy32 = xy.astype(np.float32)
    cells = None if grid is None else flat_cells(grid, xy32)
    keep = np.abs(heading).max(axis=1) <= config.max_heading_rad + 1e-9
    xy32, curv32 = xy32[keep], curv.astype(np.float32)[keep]
    cells = None if cells is None else cells[keep]
    return Lattice(xy32, heading[keep].astype(np.float32), curv32, (curv32**2).sum(axis=1), config.step_m, grid,
                   cells)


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

    ``lattice`` is ``build_lattice(config, cost_map.grid)`` when the caller keeps one (it
    is the same for every frame: ~0.1 s to build); otherwise it is built here.
    """
    lat = lattice if lattice is not None else build_lattice(config, cost_map.grid)
    ok_dir = direction_mask(lat.heading_rad[:, -1], direction, config)
    if not ok_dir.any():
        raise NavvizError(f"planner: no candidate turns {direction}; widen PlannerConfig.curvatures_1pm")
    cand = np.nonzero(ok_dir)[0]
    cells = lat.cells if lat.cells is not None and lat.grid == cost_map.grid else flat_cells(cost_map.grid, lat.xy_m)
    if len(cand) < len(cells):
        cells = cells[cand]
    # flat layers with one padding cell at the end for "off the grid"
    cm_cfg = cost_map.config
    cost = np.append(cost_map.cost.ravel(), np.float32(-np.log(cm_cfg.p_unknown + cm_cfg.eps)))
    dist = np.append(cost_map.obstacle_distance_m.ravel(), np.float32(np.inf))
    costs = np.take(cost, cells)
    blocked = np.take(dist < config.clearance_m, cells)
    n = costs.shape[1]
    stop = np.where(blocked.any(axis=1), blocked.argmax(axis=1), n)  # (C,) points driven
    driven = np.concatenate([np.zeros((len(costs), 1), np.float32), np.cumsum(costs, axis=1)], axis=1)
    driven = driven[np.arange(len(costs)), stop]
    curv = config.curvature_weight * lat.curvature_sq_sum[cand]
    score = (driven + (n - stop) * np.float32(config.stop_cost_per_m * lat.step_m) + curv) * lat.step_m
    best = int(np.argmin(score))
    i, keep = int(cand[best]), max(int(stop[best]), 1)
    path_cells = cells[best, :keep]
    return PlannedPath(
        xy_vehicle_m=lat.xy_m[i, :keep].astype(np.float64), heading_rad=lat.heading_rad[i, :keep].astype(np.float64),
        curvature_1pm=lat.curvature_1pm[i, :keep].astype(np.float64), cost=float(score[best]),
        mean_cost=float(cost[path_cells].mean()), min_clearance_m=float(dist[path_cells].min()),
        clear=bool(stop[best] > 0), direction=direction, candidates=len(cand),
        stop_m=None if stop[best] == n else float(max(int(stop[best]) - 1, 0) * lat.step_m),
    )


def point_at_distance(xy_m: np.ndarray, distance_m: float) -> np.ndarray | None:
    """The point (2,) ``distance_m`` metres of arc length along ``xy_m: (n, 2)``; None if shorter."""
    s = arc_length(xy_m)
    if len(s) == 0 or s[-1] < distance_m - 1e-3:  # 1 mm: float noise of world-frame poses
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
