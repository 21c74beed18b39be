"""Scoring a closed-loop run like a driving benchmark.

Per step the loop records the truth (``StepTruth``): progress on the route's lane path,
lateral offset, off-road, left of the centre line, the objects the vehicle's footprint
touches; ``score_trace`` turns a run's records into a ``DriveScore``:

- ``completion_pct``: route distance the system drove itself, over the route length (the
  metres an intervention skipped do not count), at most 100;
- ``completed``: the route's end reached with no intervention;
- ``wrong_turns``: interventions because the vehicle left the route at a junction;
- ``collisions_*``: contacts begun with vehicles (moving or parked cars, cyclists),
  pedestrians, buildings (and trees, poles); a contact that lasts counts once;
- ``off_road_s``: time with a footprint corner off the asphalt; ``left_of_centre_s``: time
  with the rear axle left of the road's centre line (outside junctions);
- ``mean_speed_mps``, ``driven_km``, ``interventions`` and ``interventions_per_km``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from navviz.session import classes as C
from navviz.sim.boxes import Boxes, overlaps, rect_corners
from navviz.sim.roads import LANE_OFFSET_M

KINDS: dict[str, tuple[int, ...]] = {
    "vehicle": (C.MOVING_CAR, C.CYCLIST, C.PARKED_CAR),
    "pedestrian": (C.PEDESTRIAN,),
    "building": (C.BUILDING, C.TREE, C.POLE),
}
EGO_LENGTH_M, EGO_WIDTH_M, EGO_CENTRE_AHEAD_M = 4.5, 1.8, 1.4  # the simulator's car


def footprint(xy_m: np.ndarray, yaw_rad: float) -> np.ndarray:
    """(4, 2) world corners of the ego's box at rear-axle pose ``xy_m (2,)``, ``yaw_rad``."""
    c = np.asarray(xy_m, float) + EGO_CENTRE_AHEAD_M * np.array([np.cos(yaw_rad), np.sin(yaw_rad)])
    return rect_corners(c, yaw_rad, EGO_LENGTH_M / 2, EGO_WIDTH_M / 2)


def contacts(foot_xy: np.ndarray, boxes: Boxes, reach_m: float = 8.0) -> set[tuple[str, int]]:
    """``{(kind, instance)}`` of the boxes the footprint ``(4, 2)`` overlaps (kinds of KINDS)."""
    if len(boxes) == 0:
        return set()
    near = np.linalg.norm(boxes.center_xy - foot_xy.mean(0), axis=1) < reach_m + np.abs(boxes.half_lw).max(1)
    if not near.any():
        return set()
    idx = np.flatnonzero(near)
    low = boxes.z_range[idx, 0] < 1.5  # tree crowns and the like are above the car
    idx = idx[low]
    hit = idx[overlaps(foot_xy, boxes.corners_xy()[idx])]
    out = set()
    for k in hit:
        for kind, cls in KINDS.items():
            if int(boxes.cls[k]) in cls:
                out.add((kind, int(boxes.instance[k])))
    return out


def left_of_centre(lateral_m: float, in_junction: bool) -> bool:
    """Is the rear axle over the road's centre line (``lateral_m`` left of the lane centre)?"""
    return (not in_junction) and lateral_m > LANE_OFFSET_M


@dataclass(frozen=True)
class StepTruth:
    """The truth of one step: time, pose, speed, progress ``s_m`` on the lane path, ``lateral_m``
    (left +), ``off_road``, ``left_of_centre``, ``touching`` ({(kind, instance)}), and
    ``reset``: an intervention put the vehicle back on the route after this step."""

    t_s: float
    xy_m: tuple[float, float]
    yaw_rad: float
    v_mps: float
    s_m: float
    lateral_m: float
    off_road: bool
    left_of_centre: bool
    touching: frozenset[tuple[str, int]]
    reset: str | None = None


@dataclass(frozen=True)
class DriveScore:
    """A run's benchmark figures (see the module docstring)."""

    completion_pct: float
    completed: bool
    wrong_turns: int
    collisions_vehicle: int
    collisions_pedestrian: int
    collisions_building: int
    off_road_s: float
    left_of_centre_s: float
    mean_speed_mps: float
    driven_km: float
    interventions: int
    interventions_per_km: float
    duration_s: float

    def to_dict(self) -> dict:
        return asdict(self)


def collision_onsets(steps: list[StepTruth]) -> list[tuple[int, str, int]]:
    """(step, kind, instance) of each contact that begins (not touching it the step before)."""
    out: list[tuple[int, str, int]] = []
    before: frozenset[tuple[str, int]] = frozenset()
    for i, st in enumerate(steps):
        out += [(i, kind, inst) for kind, inst in sorted(st.touching - before)]
        before = st.touching if st.reset is None else frozenset()
    return out


def score_trace(steps: list[StepTruth], start_s_m: float, end_s_m: float, dt_s: float) -> DriveScore:
    """The benchmark figures of a run's step records on a route from ``start_s_m`` to ``end_s_m``."""
    if not steps:
        return DriveScore(0.0, False, 0, 0, 0, 0, 0.0, 0.0, 0.0, 0.0, 0, 0.0, 0.0)
    s = np.array([st.s_m for st in steps])
    reset = np.array([st.reset is not None for st in steps])
    # after a reset the next step starts a new stretch at the vehicle's new place
    starts = np.concatenate([[True], reset[:-1]])
    driven = _driven_m(steps, starts)
    gained = _self_gained(s, starts)
    length = max(end_s_m - start_s_m, 1e-6)
    onsets = collision_onsets(steps)
    n_int = int(reset.sum())
    km = driven / 1000.0
    return DriveScore(
        completion_pct=float(min(100.0, 100.0 * gained / length)),
        completed=bool(s[-1] >= end_s_m - 1e-6 and n_int == 0),
        wrong_turns=sum(st.reset == "wrong_turn" for st in steps),
        collisions_vehicle=sum(k == "vehicle" for _, k, _ in onsets),
        collisions_pedestrian=sum(k == "pedestrian" for _, k, _ in onsets),
        collisions_building=sum(k == "building" for _, k, _ in onsets),
        off_road_s=float(dt_s * sum(st.off_road for st in steps)),
        left_of_centre_s=float(dt_s * sum(st.left_of_centre for st in steps)),
        mean_speed_mps=float(np.mean([st.v_mps for st in steps])),
        driven_km=float(km),
        interventions=n_int,
        interventions_per_km=float(n_int / km) if km > 0 else float("nan"),
        duration_s=float(len(steps) * dt_s),
    )


def _self_gained(s_m: np.ndarray, starts: np.ndarray) -> float:
    """Sum over stretches (each begins where ``starts``) of the furthest progress minus the first."""
    total, first, best = 0.0, 0.0, -np.inf
    for s, new in zip(s_m, starts):
        if new:
            if np.isfinite(best):
                total += best - first
            first = best = float(s)
        best = max(best, float(s))
    return total + (best - first if np.isfinite(best) else 0.0)


def _driven_m(steps: list[StepTruth], starts: np.ndarray) -> float:
    """Metres the vehicle moved (a reset's jump not included)."""
    xy = np.array([st.xy_m for st in steps])
    d = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    return float(d[~starts[1:]].sum())
