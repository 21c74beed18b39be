"""Cost maps and plans over a whole drive: trajectory NLL and planner deviation/clearance.

The path image of each frame comes from a caller's function (the model's prediction, the
weak label, the geometric baseline), so this module needs nothing from the model stage.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass

import numpy as np

from navviz.costmap.fusion import CostMapBuilder, CostMapConfig, trajectory_nll
from navviz.costmap.planner import Direction, PlannerConfig, build_lattice, path_deviation, plan_path
from navviz.labels.trajectory import future_trajectory_vehicle
from navviz.session import Session


@dataclass(frozen=True)
class DriveReport:
    """Per-frame results, (n,) arrays over ``frames``: ``nll_5m``, ``nll_10m`` (NaN where
    the drive ends too soon), ``dev_5m``, ``dev_10m`` planner deviation from the human
    path in metres (NaN where the plan or the drive is shorter), ``clearance_m`` planner
    distance to the nearest obstacle cell, ``clear``, ``stop_m`` where the plan stops
    before an obstacle (NaN: it runs its full length)."""

    frames: np.ndarray
    nll_5m: np.ndarray
    nll_10m: np.ndarray
    dev_5m: np.ndarray
    dev_10m: np.ndarray
    clearance_m: np.ndarray
    clear: np.ndarray
    stop_m: np.ndarray

    def summary(self) -> dict[str, float]:
        """Means (NaN-aware), the paper's probabilities exp(-mean NLL), planner stats."""
        def m(a: np.ndarray) -> float:
            return float(np.nanmean(a)) if np.isfinite(a).any() else float("nan")

        fin = self.clearance_m[np.isfinite(self.clearance_m)]
        return {
            "frames": float(len(self.frames)), "nll_5m": m(self.nll_5m), "nll_10m": m(self.nll_10m),
            "prob_5m": float(np.exp(-m(self.nll_5m))), "prob_10m": float(np.exp(-m(self.nll_10m))),
            "dev_5m_mean": m(self.dev_5m), "dev_10m_mean": m(self.dev_10m),
            "dev_5m_median": float(np.nanmedian(self.dev_5m)) if np.isfinite(self.dev_5m).any() else float("nan"),
            "dev_10m_median": float(np.nanmedian(self.dev_10m)) if np.isfinite(self.dev_10m).any() else float("nan"),
            "clear_share": float(self.clear.mean()) if len(self.clear) else float("nan"),
            "stop_share": float(np.isfinite(self.stop_m).mean()) if len(self.stop_m) else float("nan"),
            "min_clearance_m": float(fin.min()) if len(fin) else float("inf"),
        }


def evaluate_drive(
    session: Session, frames: Iterable[int], path_prob: Callable[[int], np.ndarray],
    direction: Callable[[int], Direction | None] | None = None, config: CostMapConfig | None = None,
    planner: PlannerConfig | None = None,
) -> DriveReport:
    """Build each frame's cost map from ``path_prob(frame) -> (H, W) float32``, score the
    human trajectory (NLL over 5 m and 10 m) and plan towards ``direction(frame)`` (any
    direction when None)."""
    config, planner = config or CostMapConfig(), planner or PlannerConfig()
    frames = np.asarray(list(frames), dtype=np.int64)
    builder = CostMapBuilder(session.manifest.calibration, config)
    lattice = build_lattice(planner, config.grid)
    rows = []
    for i in frames:
        cm = builder.build(path_prob(int(i)), session.laser(int(i)))
        fut = future_trajectory_vehicle(session, int(i), 10.0, spacing_m=config.grid.cell_m)
        full = len(fut) > 1 and np.linalg.norm(np.diff(fut, axis=0), axis=1).sum() >= 10.0 - 1e-3
        near = fut[np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(fut, axis=0), axis=1))]) <= 5.0 + 1e-9]
        plan = plan_path(cm, direction(int(i)) if direction else None, planner, lattice)
        dev = path_deviation(plan.xy_vehicle_m, fut)
        rows.append((trajectory_nll(cm, near) if len(fut) > 1 else np.nan, trajectory_nll(cm, fut) if full else np.nan,
                     dev[5.0], dev[10.0], plan.min_clearance_m, plan.clear,
                     np.nan if plan.stop_m is None else plan.stop_m))
    a = np.array(rows, dtype=np.float64).reshape(-1, 7)
    return DriveReport(frames, a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5].astype(bool), a[:, 6])
