"""The normalised trajectory likelihood: how well a cost map predicts each step of the human.

The paper's Table III figure (``navviz.costmap.trajectory_nll``, kept as ``nll_5m`` /
``nll_10m``) is the mean of -log(potential) over the cells the human drives through. It is
not normalised: a cost map that calls every cell "path" scores about 0 and wins.

``step_nll`` normalises over each step's candidates: the human's future trajectory, sampled
at the grid's cell size, moves from a cell to one of its 8 neighbours; the probability of the
step is the potential of the cell it went to over the sum of the potentials of all 8
(``+ eps`` each, so a zero map is uniform too). Its mean -log is ``nll_norm``: a constant
map scores exactly log 8 = 2.079 (chance), a map can only do better by putting more
potential where the human goes than beside it. Only steps from a cell whose 8 neighbours
the camera all sees are scored: the blind zone in front of the bumper (which the cost map
fills from the prediction's near edge) and the ground beyond the view never enter, and the
set of steps is the same for every model.
"""

from __future__ import annotations

import math

import numpy as np

from navviz.costmap.grid import GridConfig

NEIGHBOURS = np.array([(-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1)])
CHANCE_NLL = math.log(len(NEIGHBOURS))  # what a constant map scores


def step_nll(potential: np.ndarray, seen: np.ndarray, xy_vehicle_m: np.ndarray, grid: GridConfig,
             eps: float = 1e-3) -> float:
    """Mean -log p(next cell | current cell) over the steps of ``xy_vehicle_m (n, 2)`` (vehicle
    frame, spaced at most one cell apart) on ``potential (X, Y)`` in [0, 1], among the 8
    neighbours; ``seen (X, Y) bool`` marks the cells the camera sees: only steps from a cell
    whose 8 neighbours are all seen count. NaN when no step counts."""
    ixy, inside = grid.cell_of(np.asarray(xy_vehicle_m, np.float64).reshape(-1, 2))
    X, Y = potential.shape
    a, b = ixy[:-1], ixy[1:]
    step = b - a
    ok = inside[:-1] & inside[1:] & (np.abs(step).max(axis=1) == 1)
    cand = a[:, None, :] + NEIGHBOURS[None]  # (m, 8, 2)
    on = (cand[..., 0] >= 0) & (cand[..., 0] < X) & (cand[..., 1] >= 0) & (cand[..., 1] < Y)
    cx, cy = np.clip(cand[..., 0], 0, X - 1), np.clip(cand[..., 1], 0, Y - 1)
    ok &= (on & seen[cx, cy]).all(axis=1)
    if not ok.any():
        return float("nan")
    pot = potential.astype(np.float64) + eps
    cand_pot = pot[cx[ok], cy[ok]]
    p = pot[b[ok, 0], b[ok, 1]] / cand_pot.sum(axis=1)
    return float(np.mean(-np.log(p)))


__all__ = ["CHANCE_NLL", "step_nll"]
