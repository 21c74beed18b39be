"""One frame through the core: instruction -> path probability -> path region -> cost map ->
planned path -> metrics. The web tool, ``evaluate``, ``export-rrd`` and ``costmap`` all call
``run_frame``; nothing else computes these, so a metric means the same number everywhere.

Definitions used by every caller:

- the *path region* is ``path_mask(prob, stages.threshold)``: the thresholded probability cut
  to the region the vehicle drives into; IOU, cover_rate and dyaw compare it with the weak
  label (NaN without a label, or when the label is empty);
- the trajectory NLL over the next 5 m and 10 m scores the human's future trajectory
  (precise poses) *resampled every cost-map cell* (so a stop does not weigh one cell many
  times) on the frame's cost map; NaN when fewer than two points are left (the drive's end);
- the planner goes the fake instruction's direction, else ``probe.plan``, else any.

Each part is cached in ``stages.cache`` on exactly what it depends on (see ``FrameCache``).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from navviz.costmap import CostMap, PlannedPath, plan_path, trajectory_nll
from navviz.directions import DIRECTIONS, Direction
from navviz.errors import NavvizError
from navviz.evaluate.likelihood import lattice_nll  # leaf modules of pure functions: no cycle
from navviz.evaluate.metrics import cover_misses, cover_rate, dyaw, iou, path_mask
from navviz.frame.predictors import baseline_of
from navviz.frame.stages import FrameStages
from navviz.labels import PathLabel, future_trajectory_vehicle
from navviz.route import Instruction, Offset, frame_instruction
from navviz.session import Calibration, LaserScan

NLL_DISTANCES_M = (5.0, 10.0)  # the paper's Table III horizons
DISPLAY_FUTURE_M = 30.0  # metres of the human's future kept for drawing and planner deviation
METRICS = ("iou", "cover_rate", "dyaw_deg", "miss_beyond", "miss_beyond_obstacle", "miss_beyond_limit",
           "miss_within", "nll_5m", "nll_10m")  # the per-frame metrics, in this order, in every product
STAGES = ("read", "instruction", "predict", "costmap", "metrics")  # the parts timed in ``FrameProducts.cpu_ms``


class ProbeError(NavvizError, ValueError):
    """A probe that names no valid instruction, offset or predictor (the web tool's too)."""


@dataclass(frozen=True)
class Probe:
    """What one frame is asked: who predicts, with which instruction, under which error."""

    variant: str = "geometric"  # who predicts: a model, a checkpoint file or a baseline (``navviz.frame.predictors``)
    fake: Direction | None = None  # a fake instruction instead of the route's (None: the aligned route)
    offset: Offset = field(default_factory=Offset)  # extra localization error: lateral m, longitudinal m, yaw rad
    centre: Literal["gps", "pose", "gps_only"] = "gps"  # the crop at the GPS fix (the paper), the precise pose
    # (+ offset), or "gps_only": the latest fix turned to the GPS track (no pose, no alignment; no offset)
    plan: Direction | None = None  # the planner's direction when no fake gives one (None: any)

    def __post_init__(self) -> None:
        for name in ("fake", "plan"):
            if getattr(self, name) is not None and getattr(self, name) not in DIRECTIONS:
                raise ProbeError(f"Probe.{name}: expected straight, left, right or None, got {getattr(self, name)!r}")
        if self.centre not in ("gps", "pose", "gps_only"):
            raise ProbeError(f"Probe.centre: expected gps, pose or gps_only, got {self.centre!r}")
        if self.centre == "gps_only" and self.offset != Offset():
            raise ProbeError("Probe: the gps_only condition takes no offset (the GPS fix is the error)")
        o = self.offset
        if not all(np.isfinite(v) for v in (o.lateral_m, o.longitudinal_m, o.yaw_rad)):
            raise ProbeError(f"Probe.offset: not finite ({o})")
        if not self.variant:
            raise ProbeError("Probe.variant: empty name")

    @property
    def direction(self) -> Direction | None:
        """The planner's direction: the fake's, else ``plan``."""
        return self.fake or self.plan


@dataclass(frozen=True)
class FrameInputs:
    """What a frame has whatever the probe: read once, cached per frame."""

    frame: int
    image: np.ndarray  # (H, W, 3) uint8 RGB camera image
    scan: LaserScan
    future_vehicle_xy_m: np.ndarray  # (n, 2) the human's next DISPLAY_FUTURE_M metres, vehicle frame
    nll_futures: Mapping[float, np.ndarray]  # distance m -> (n, 2) the human's future resampled every cell


@dataclass(frozen=True)
class FramePath:
    """The first half of a frame: the instruction and the path predicted from it."""

    instruction: Instruction
    path_prob: np.ndarray  # (H, W) float32 in [0, 1]
    path_region: np.ndarray  # (H, W) bool: ``path_mask(path_prob, threshold)``


@dataclass(frozen=True)
class FrameProducts:
    """Everything one frame computes for one probe (vehicle frame unless named world)."""

    frame: int
    probe: Probe
    inputs: FrameInputs
    instruction: Instruction
    path_prob: np.ndarray  # (H, W) float32 in [0, 1]
    path_region: np.ndarray  # (H, W) bool
    cost_map: CostMap
    plan: PlannedPath | None  # None when not asked for (``run_frame(plan=False)``)
    label: PathLabel | None  # the weak label the metrics compare with, if given
    metrics: Mapping[str, float]  # METRICS, NaN where not measurable
    gps_error_m: float  # |GPS fix - precise pose|
    instruction_error_m: float  # |instruction centre - precise pose|: the localization error the model saw
    cpu_ms: Mapping[str, float] = field(default_factory=dict)  # CPU time of this call per STAGES part (0: cached)

    @property
    def planned_vehicle_xy_m(self) -> np.ndarray | None:
        return None if self.plan is None else np.asarray(self.plan.xy_vehicle_m)


def frame_inputs(stages: FrameStages, frame: int) -> FrameInputs:
    """The camera image, laser scan and human futures of ``frame`` (cached)."""
    s = stages.session
    if not 0 <= frame < s.num_frames:
        raise NavvizError(f"{s.folder}: frame {frame} outside 0..{s.num_frames - 1}")

    def read() -> FrameInputs:
        futures = {d: future_trajectory_vehicle(s, frame, d, spacing_m=stages.cell_m) for d in NLL_DISTANCES_M}
        return FrameInputs(frame, s.image(frame), s.laser(frame), future_trajectory_vehicle(s, frame, DISPLAY_FUTURE_M),
                           futures)

    return stages.cache.get("inputs", frame, read)


def frame_instruction_of(stages: FrameStages, frame: int, probe: Probe) -> Instruction:
    """The instruction ``probe`` asks for at ``frame`` (cached on frame, fake, offset, centre)."""
    key = (frame, probe.fake, probe.offset, probe.centre)
    return stages.cache.get("instruction", key, lambda: frame_instruction(
        stages.session, stages.alignment, frame, stages.renderer.config, source=probe.centre, offset=probe.offset,
        fake=probe.fake, renderer=stages.renderer))


def _prob_key(frame: int, probe: Probe) -> tuple:
    return (frame, probe.variant, probe.fake, probe.offset, probe.centre)


def predict_paths(stages: FrameStages, frame: int, probes: Sequence[Probe]) -> list[FramePath]:
    """The instruction and path of each probe at ``frame``; the probes a network answers and
    that are not cached yet go through it in one batch per network (the web tool's compare
    mode, the evaluation's conditions)."""
    got: dict[tuple, FramePath] = {}
    todo: dict[str, list[Probe]] = {}
    for p in probes:
        hit = stages.cache.peek("path", _prob_key(frame, p))
        if isinstance(hit, FramePath):
            got[_prob_key(frame, p)] = hit
        else:
            todo.setdefault(p.variant, []).append(p)
    for name, group in todo.items():
        insts = [frame_instruction_of(stages, frame, p) for p in group]
        baseline = baseline_of(name)
        if baseline is not None:
            probs = [baseline(stages, frame, inst, p) for inst, p in zip(insts, group, strict=True)]
        else:
            image = frame_inputs(stages, frame).image
            model = stages.predictors.model(name)
            probs = list(model.predict_batch([image] * len(group), [i.image for i in insts]))
        for p, inst, prob in zip(group, insts, probs, strict=True):
            prob = np.asarray(prob, np.float32)
            path = FramePath(inst, prob, path_mask(prob, stages.threshold))
            stages.cache.put("path", _prob_key(frame, p), path)
            got[_prob_key(frame, p)] = path
    return [got[_prob_key(frame, p)] for p in probes]


class CpuLaps:
    """Thread-CPU milliseconds per named part: ``lap(part)`` charges the time since the last lap
    (or creation) to ``part``; ``ms`` holds them (the per-stage figures of FrameProducts and the page)."""

    def __init__(self) -> None:
        self.ms: dict[str, float] = {}
        self._c = time.thread_time()

    def lap(self, part: str) -> None:
        now = time.thread_time()
        self.ms[part] = 1000.0 * (now - self._c)
        self._c = now


def frame_metrics(region: np.ndarray, label: PathLabel | None, cost_map: CostMap | None,
                  nll_futures: Mapping[float, np.ndarray], calibration: Calibration,
                  seen: np.ndarray | None = None) -> dict[str, float]:
    """METRICS of one path region against the weak label, and the human trajectory's NLL on
    its cost map (definitions: the module docstring; ``navviz.evaluate.metrics``); given
    ``seen`` (the cells the camera sees), the normalised likelihood ``nll_norm_5m`` /
    ``nll_norm_10m`` too (``navviz.evaluate.likelihood``: among a lattice of arcs), with its chance
    ``nll_chance_5m`` / ``nll_chance_10m`` (log of the candidates scored)."""
    nan = float("nan")
    out = dict.fromkeys(METRICS, nan)
    if label is not None and label.path_mask.any():
        real = label.path_mask
        beyond, within = cover_misses(region, real)
        out.update(iou=iou(region, real), cover_rate=cover_rate(region, real), dyaw_deg=dyaw(region, real, calibration),
                   miss_beyond=beyond, miss_within=within,
                   miss_beyond_obstacle=beyond if label.blocked else 0.0 * beyond,  # 0, or NaN with beyond
                   miss_beyond_limit=0.0 * beyond if label.blocked else beyond)
    for d, fut in nll_futures.items():
        out[f"nll_{d:g}m"] = float(trajectory_nll(cost_map, fut)) if cost_map is not None and len(fut) > 1 else nan
        if seen is not None and cost_map is not None:
            nll, k = lattice_nll(cost_map.potential, seen, fut, cost_map.grid, cost_map.config.eps)
            out[f"nll_norm_{d:g}m"], out[f"nll_chance_{d:g}m"] = nll, math.log(k) if k else nan
    return out


def run_frame(stages: FrameStages, frame: int, probe: Probe, label: PathLabel | None = None,
              plan: bool = True) -> FrameProducts:
    """``frame`` through every stage for ``probe``; ``label`` is the frame's weak label when
    the caller has it (``stages.label(frame)``; the web tool computes it off the redraw),
    for the label metrics; ``plan=False`` skips the planner (the evaluation does not plan)."""
    laps = CpuLaps()
    cpu, lap = laps.ms, laps.lap

    inputs = frame_inputs(stages, frame)
    lap("read")
    inst = frame_instruction_of(stages, frame, probe)
    lap("instruction")
    path = predict_paths(stages, frame, [probe])[0]
    lap("predict")
    key = _prob_key(frame, probe)
    cm = stages.cache.get("cost_map", key, lambda: stages.costmaps.build(path.path_prob, inputs.scan))
    planned = (stages.cache.get("plan", (key, probe.direction),
                                lambda: plan_path(cm, probe.direction, stages.planner, stages.lattice))
               if plan else None)
    lap("costmap")
    metrics = stages.cache.get("metrics", (key, label is not None), lambda: frame_metrics(
        path.path_region, label, cm, inputs.nll_futures, stages.session.manifest.calibration,
        stages.costmaps.projection.visible if stages.normalised_nll else None))
    pose_xy = stages.pose_xyzyaw[frame, :2]
    gps_err = float(np.linalg.norm(stages.gps_xy_m[frame] - pose_xy))
    inst_err = float(np.linalg.norm(np.asarray(inst.center_xy_m, np.float64)[:2] - pose_xy))
    lap("metrics")
    return FrameProducts(frame, probe, inputs, inst, path.path_prob, path.path_region, cm, planned, label,
                         dict(metrics), gps_err, inst_err, cpu)
