"""The normalised trajectory likelihood: how well a cost map predicts each step of the human.

The paper's Table III figure (``navviz.costmap.trajectory_nll``, kept as ``nll_5m`` /
``nll_10m``) is the mean of -log(potential) over the cells the human drives through. It is
not normalised: a cost map that calls every cell "path" scores about 0 and wins.

``step_nll`` normalises over each step's candidates: the human's future trajectory, sampled
at the grid's cell size, moves from a cell to one of its 8 neighbours; the probability of the
step is the potential of the cell it went to over the sum of the potentials of all 8
(``+ eps`` each, so a zero map is uniform too). Its mean -log is ``nll_norm``: a constant
map scores exactly log 8 = 2.079 (chance), a map can only do better by putting more
potential where the human goes than beside it. Cells the camera does not see (the blind
zone in front of the bumper and beyond the view; the cost map fills them from the
prediction's near edge) take the prior ``p_unknown``, and only steps into cells the
camera sees are scored, so the set of steps is the same for every model.
"""

from __future__ import annotations

import math

import numpy as np

from navviz.costmap.grid import GridConfig

NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
CHANCE_NLL = math.log(len(NEIGHBOURS))  # what a constant map scores


def step_nll(potential: np.ndarray, seen: np.ndarray, xy_vehicle_m: np.ndarray, grid: GridConfig,
             p_unknown: float = 0.5, eps: float = 1e-3) -> float:
    """Mean -log p(next cell | current cell) over the steps of ``xy_vehicle_m (n, 2)`` (vehicle
    frame, spaced at most one cell apart) on ``potential (X, Y)`` in [0, 1], among the 8
    neighbours; ``seen (X, Y) bool`` marks the cells the camera sees (others take
    ``p_unknown``; only steps into seen cells count). NaN when no step counts."""
    ixy, inside = grid.cell_of(np.asarray(xy_vehicle_m, np.float64).reshape(-1, 2))
    X, Y = potential.shape
    pot = np.where(seen, potential, np.float32(p_unknown)).astype(np.float64) + eps
    a, b = ixy[:-1], ixy[1:]
    step = b - a
    ok = inside[:-1] & inside[1:] & (np.abs(step).max(axis=1) == 1) & seen[b[:, 0], b[:, 1]]
    if not ok.any():
        return float("nan")
    a, b = a[ok], b[ok]
    cand = a[:, None, :] + NEIGHBOURS[None]  # (m, 8, 2)
    on = (cand[..., 0] >= 0) & (cand[..., 0] < X) & (cand[..., 1] >= 0) & (cand[..., 1] < Y)
    cx, cy = np.clip(cand[..., 0], 0, X - 1), np.clip(cand[..., 1], 0, Y - 1)
    cand_pot = np.where(on, pot[cx, cy], p_unknown + eps)
    p = pot[b[:, 0], b[:, 1]] / cand_pot.sum(axis=1)
    return float(np.mean(-np.log(p)))


__all__ = ["CHANCE_NLL", "step_nll"]
