"""The normalised trajectory likelihood: how well a cost map picks the way the human went.

The paper's Table III figure (``navviz.costmap.trajectory_nll``, kept as ``nll_5m`` /
``nll_10m``) is the mean of -log(potential) over the cells the human drives through. It is
not normalised: a cost map that calls every cell "path" scores about 0 and wins.

``lattice_nll`` normalises it over the planner's choices. A lattice of ``N_ARCS`` arcs of
constant curvature (|curvature| <= ``MAX_CURVATURE``, i.e. turns down to a 5 m radius) leaves
the vehicle with the human trajectory's length; the human trajectory takes the place of the
arc nearest to it. Each candidate ``j`` scores the paper's figure ``s_j`` (mean -log(potential
+ eps) over its points), and the candidates form a distribution ``p_j ~ exp(-s_j)``; the
metric is ``-log p_human``. A constant map gives every candidate the same score: exactly
``log K`` (chance, K the candidates scored). A map does better only by putting more potential
on the way the human went than on the other ways it could have gone: on a straight road
many arcs stay on the road, at a junction only the instructed branch does.

Only points the camera sees count (``seen``): the blind zone in front of the bumper, which
the cost map fills from the prediction's near edge, never enters (the view starts 3.6 m ahead of the
rear axle on the simulated car, so about 1.4 m of a 5 m trajectory is scored); a candidate
with less than ``MIN_SEEN_M`` in view is not scored, and a frame whose human trajectory is not in
view scores NaN. ``seen`` does not depend on the model, so every model is scored on the
same candidates and frames.
"""

from __future__ import annotations

import math

import numpy as np

from navviz.costmap.grid import GridConfig

N_ARCS = 21  # candidates of the lattice, the human's included
MAX_CURVATURE = 0.2  # 1/m: a 5 m turning radius, the tightest junction turn
MIN_SEEN_M = 1.0  # metres of a candidate that must be in view for it to be scored
CHANCE_NLL = math.log(N_ARCS)  # what a constant map scores when every candidate is in view


def arc_lattice(length_m: float, n_points: int, n_arcs: int = N_ARCS,
                max_curvature: float = MAX_CURVATURE) -> np.ndarray:
    """``(n_arcs, n_points, 2)`` arcs of constant curvature from the vehicle's origin (x ahead,
    y left), evenly spaced over ``length_m`` of arc length."""
    s = np.linspace(0.0, length_m, n_points)
    k = np.linspace(-max_curvature, max_curvature, n_arcs)[:, None]
    straight = np.abs(k) < 1e-12
    ks = np.where(straight, 1.0, k)
    x = np.where(straight, s, np.sin(ks * s) / ks)
    y = np.where(straight, 0.0, (1.0 - np.cos(ks * s)) / ks)
    return np.stack([x, y], axis=-1)


def lattice_nll(potential: np.ndarray, seen: np.ndarray, xy_vehicle_m: np.ndarray, grid: GridConfig,
                eps: float = 1e-3) -> tuple[float, int]:
    """``(-log p_human, K)``: the human trajectory ``xy_vehicle_m (n, 2)`` (vehicle frame, from
    the origin, evenly spaced) among the arc lattice on ``potential (X, Y)`` in [0, 1];
    ``seen (X, Y) bool`` marks the cells the camera sees. ``(nan, 0)`` when the human
    trajectory is not in view or nothing else is. Chance is ``log K``."""
    human = np.asarray(xy_vehicle_m, np.float64).reshape(-1, 2)
    if len(human) < 2:
        return float("nan"), 0
    length = float(np.linalg.norm(np.diff(human, axis=0), axis=1).sum())
    cands = arc_lattice(length, len(human))
    nearest = int(np.argmin(np.linalg.norm(cands - human[None], axis=2).mean(axis=1)))
    cands[nearest] = human
    ixy, inside = grid.cell_of(cands.reshape(-1, 2))
    ix, iy = ixy[:, 0].reshape(cands.shape[:2]), ixy[:, 1].reshape(cands.shape[:2])
    ok = inside.reshape(cands.shape[:2]) & seen[ix, iy]
    spacing = length / max(len(human) - 1, 1)
    scored = ok.sum(axis=1) * spacing >= MIN_SEEN_M - 1e-9
    if not scored[nearest] or scored.sum() < 2:
        return float("nan"), 0
    nll = -np.log(potential[ix, iy].astype(np.float64) + eps)
    s = np.where(ok, nll, 0.0).sum(axis=1) / np.maximum(ok.sum(axis=1), 1)
    s = s[scored]
    h = s[int(scored[:nearest].sum())]
    lo = s.min()
    return float(h - lo + math.log(np.exp(lo - s).sum())), int(scored.sum())


__all__ = ["CHANCE_NLL", "MAX_CURVATURE", "MIN_SEEN_M", "N_ARCS", "arc_lattice", "lattice_nll"]
