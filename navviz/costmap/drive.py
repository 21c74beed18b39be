"""What a drive's cost maps and plans score, frame by frame: ``DriveReport`` and its summary.

``navviz.frame.score_drive`` fills it from ``run_frame`` (``navviz costmap --drive``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
