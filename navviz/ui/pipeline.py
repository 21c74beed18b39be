"""One frame through the core, as the page shows it: instruction, path, cost map, metrics.

``DriveContext`` holds what is computed once per opened session (route points, the
alignment, poses and GPS at frame times: a few numbers per frame, never images).
``compute_frame(ctx, frame, probe)`` is pure given its inputs and returns a frozen
``FrameResult``; the page only draws it. What a frame needs whatever the probe (the
camera image, the laser scan, the human's future, the route nearby) is read by
``frame_inputs``, so the page can keep it across probe changes.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field, replace
from typing import Any, Literal

import numpy as np

from navviz.evaluate import metrics as M
from navviz.geometry import world_to_vehicle_2d
from navviz.session import LaserScan, Session
from navviz.ui import seams

Source = Literal["route", "straight", "left", "right"]
SOURCES: tuple[str, ...] = ("route", "straight", "left", "right")
FAKES: tuple[str, ...] = ("straight", "left", "right")
_SERIALS = itertools.count(1)


@dataclass(frozen=True)
class Probe:
    """What the user asks the model: instruction source, GPS offset, model variant."""

    source: Source = "route"  # aligned route, or one of the fake instructions
    lateral_m: float = 0.0  # GPS offset to the left of the route heading, metres
    longitudinal_m: float = 0.0  # GPS offset along the route heading, metres
    heading_deg: float = 0.0  # heading offset, degrees (counter-clockwise)
    variant: str = "geometric"  # model variant (see seams.Predictors.variants())
    compare: bool = False  # also predict the three fakes side by side

    def __post_init__(self) -> None:
        if self.source not in SOURCES:
            raise ValueError(f"Probe.source: expected one of {SOURCES}, got {self.source!r}")
        for name in ("lateral_m", "longitudinal_m", "heading_deg"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"Probe.{name}: not finite")


@dataclass
class DriveContext:
    """Per-session data computed once: route points, alignment, poses/GPS at frames."""

    session: Session
    rp: Any
    alignment: Any
    revision: int | None
    pose_xyzyaw: np.ndarray  # (N, 4) float64 precise pose at frame stamps
    gps_xy_m: np.ndarray  # (N, 2) float64 GPS at frame stamps
    version: int = 0  # bumped when the alignment changes
    aligner: Any = None  # the route stage's incremental Aligner, made on the first edit
    renderer: Any = None  # the route stage's InstructionRenderer (keeps the map's road mask)
    costmap_tools: Any = None  # (CostMapBuilder, planner Lattice), made once per camera
    pixel_ground: Any = None  # each pixel's flat-ground point, made once per camera
    serial: int = 0  # unique per opened session (cache keys; ids of freed objects are reused)

    @classmethod
    def open(cls, session: Session) -> DriveContext:
        alignment, revision = seams.load_alignment(session)
        rp = seams.route_geometry(session, alignment)
        return cls(session, rp, alignment, revision, session.pose_at_frames(), session.gps_at_frames(),
                   renderer=seams.make_renderer(session, alignment),
                   costmap_tools=seams.costmap_tools(session.manifest.calibration),
                   pixel_ground=seams.pixel_ground(session.manifest.calibration), serial=next(_SERIALS))

    def with_alignment(self, alignment: Any, revision: int | None) -> DriveContext:
        return replace(self, alignment=alignment, revision=revision, version=self.version + 1)


@dataclass(frozen=True)
class FrameResult:
    """Everything drawn for one frame (vehicle frame unless named world)."""

    frame: int
    stamp_s: float
    image: np.ndarray  # (H, W, 3) uint8 RGB camera image
    sources: tuple[str, ...]  # what each instruction / path below is ("route", "left", ...)
    instructions: tuple[np.ndarray, ...]  # (S, S, 3) uint8 each
    path_probs: tuple[np.ndarray, ...]  # (H, W) float32 each, the first is the probed one
    path_masks: tuple[np.ndarray, ...]  # (H, W) bool each: ``path_mask`` of each prob, made once per frame
    instruction_center_xy_m: np.ndarray  # (2,) world, where the instruction was centred
    real_mask: np.ndarray | None  # (H, W) bool weak label, None without navviz.labels
    scan: LaserScan
    future_vehicle_xy_m: np.ndarray  # (n, 2) the human's next ~15 m
    route_vehicle_xy_m: np.ndarray  # (k, 2) route points within 40 m
    cost_map: Any | None
    planned_vehicle_xy_m: np.ndarray | None
    metrics: dict[str, float]
    timings_ms: dict[str, float] = field(default_factory=dict)  # wall time per stage
    cpu_ms: dict[str, float] = field(default_factory=dict)  # CPU time of the computing thread per stage


@dataclass(frozen=True)
class FrameInputs:
    """What a frame shows whatever the probe: read once per frame, kept across probe changes."""

    frame: int
    image: np.ndarray  # (H, W, 3) uint8 RGB
    scan: LaserScan
    future_vehicle_xy_m: np.ndarray
    route_vehicle_xy_m: np.ndarray


def frame_inputs(ctx: DriveContext, frame: int) -> FrameInputs:
    """The camera image, laser scan, human future and route nearby of ``frame``."""
    s = ctx.session
    return FrameInputs(frame, s.image(frame), s.laser(frame), future_trajectory(ctx, frame), route_nearby(ctx, frame))


def future_trajectory(ctx: DriveContext, frame: int, length_m: float = 15.0) -> np.ndarray:
    """(n, 2) vehicle-frame precise positions from ``frame`` on, until ``length_m`` driven."""
    s = ctx.session
    t0 = float(s.frame_stamp_s[frame])
    a = int(np.searchsorted(s.pose_stamp_s, t0))
    pose = ctx.pose_xyzyaw[frame]
    xy_world = [pose[:2]]
    travelled, b = 0.0, a
    while b < len(s.pose_stamp_s) and travelled < length_m and b - a < 5000:
        step = np.asarray(s.poses_xyz_yaw[b:b + 64, :2])
        xy_world.extend(step)
        travelled = float(np.sum(np.linalg.norm(np.diff(np.asarray(xy_world), axis=0), axis=1)))
        b += 64
    xy = np.asarray(xy_world)
    seg = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    xy = xy[seg <= length_m]
    return world_to_vehicle_2d(xy, pose[[0, 1, 3]])


def cut_at_length(xy: np.ndarray, length_m: float) -> np.ndarray:
    """The first ``length_m`` metres of a polyline (n, 2)."""
    if len(xy) < 2:
        return xy
    seg = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    return xy[seg <= length_m]


def route_nearby(ctx: DriveContext, frame: int, radius_m: float = 40.0) -> np.ndarray:
    """(k, 2) route points within ``radius_m`` of the vehicle, in the vehicle frame."""
    pose = ctx.pose_xyzyaw[frame]
    xy = ctx.rp.xy_m
    near = np.linalg.norm(xy - pose[:2], axis=1) <= radius_m
    return world_to_vehicle_2d(xy[near], pose[[0, 1, 3]])


def _metrics(ctx: DriveContext, frame: int, pred: np.ndarray, real: np.ndarray | None, cm: Any,
             future: np.ndarray, centre_xy_m: np.ndarray) -> dict[str, float]:
    calib = ctx.session.manifest.calibration
    nan = float("nan")
    out = {"iou": nan, "cover_rate": nan, "dyaw_deg": nan}
    if real is not None:
        out = {"iou": M.iou(pred, real), "cover_rate": M.cover_rate(pred, real), "dyaw_deg": M.dyaw(pred, real, calib)}
    out["nll_5m"] = seams.trajectory_nll(cm, cut_at_length(future, 5.0))
    out["nll_10m"] = seams.trajectory_nll(cm, cut_at_length(future, 10.0))
    out["gps_error_m"] = float(np.linalg.norm(ctx.gps_xy_m[frame] - ctx.pose_xyzyaw[frame, :2]))
    out["instruction_error_m"] = float(np.linalg.norm(centre_xy_m - ctx.pose_xyzyaw[frame, :2]))
    return out


def compute_frame(ctx: DriveContext, frame: int, probe: Probe, predictors: seams.Predictors,
                  real_mask: np.ndarray | None = None, inputs: FrameInputs | None = None) -> FrameResult:
    """Run one frame through instruction -> path -> cost map -> metrics; ``real_mask`` is
    the frame's weak label (H, W) bool when known (see ``LabelCache``), for IOU & co.;
    ``inputs`` the frame's ``frame_inputs`` if already read (else they are read here)."""
    t = {"start": time.perf_counter()}
    tc = {"start": time.thread_time()}

    def mark(stage: str) -> None:
        t[stage], tc[stage] = time.perf_counter(), time.thread_time()

    s = ctx.session
    if inputs is None or inputs.frame != frame:
        inputs = frame_inputs(ctx, frame)
    mark("read")  # ~0 when the page kept the frame's inputs
    image = inputs.image
    sources = [probe.source] + ([f for f in FAKES if f != probe.source] if probe.compare else [])
    offset = (probe.lateral_m, probe.longitudinal_m, float(np.radians(probe.heading_deg)))
    insts, centre = [], None
    for src in sources:
        img, c, _ = seams.instruction_image(s, ctx.alignment, ctx.rp, frame, ctx.gps_xy_m[frame], offset,
                                            None if src == "route" else src, ctx.renderer)
        insts.append(img)
        centre = c if centre is None else centre
    mark("instruction")
    directions = [_direction(ctx, frame, src) for src in sources]
    probs = seams.predict_paths(predictors, probe.variant, [image] * len(sources), insts, directions,
                                s.manifest.calibration, ctx.pixel_ground)
    mark("predict")
    cm = seams.cost_map(probs[0], s, frame, ctx.costmap_tools, inputs.scan)
    planned = seams.plan(cm, None if probe.source == "route" else probe.source, ctx.costmap_tools)
    mark("costmap")
    real = real_mask
    future = inputs.future_vehicle_xy_m
    masks = tuple(M.path_mask(p) for p in probs)
    metrics = _metrics(ctx, frame, masks[0], real, cm, future, centre)
    mark("metrics")
    keys = list(t)
    timings = {k: 1000.0 * (t[k] - t[p]) for p, k in zip(keys[:-1], keys[1:], strict=True)}
    cpu = {k: 1000.0 * (tc[k] - tc[p]) for p, k in zip(keys[:-1], keys[1:], strict=True)}
    return FrameResult(
        frame, float(s.frame_stamp_s[frame]), image, tuple(sources), tuple(insts), tuple(probs), masks, centre, real,
        inputs.scan, future, inputs.route_vehicle_xy_m, cm, planned, metrics, timings, cpu,
    )


def with_real_mask(ctx: DriveContext, res: FrameResult, real_mask: np.ndarray | None) -> FrameResult:
    """``res`` with the frame's weak label arriving late: only the metrics that compare with
    the label change (the instruction, paths and cost map do not depend on it), so this
    equals ``compute_frame(..., real_mask)`` without running the stages again."""
    t0, c0 = time.perf_counter(), time.thread_time()
    metrics = _metrics(ctx, res.frame, res.path_masks[0], real_mask, res.cost_map, res.future_vehicle_xy_m,
                       res.instruction_center_xy_m)
    wall = {k: 0.0 for k in res.timings_ms} | {"metrics": 1000.0 * (time.perf_counter() - t0)}
    cpu = {k: 0.0 for k in res.cpu_ms} | {"metrics": 1000.0 * (time.thread_time() - c0)}
    return replace(res, real_mask=real_mask, metrics=metrics, timings_ms=wall, cpu_ms=cpu)


def _direction(ctx: DriveContext, frame: int, source: str) -> str:
    """The direction the geometric variant draws: the fake, or where the route turns."""
    if source != "route":
        return source
    ahead = route_nearby(ctx, frame, 25.0)
    ahead = ahead[ahead[:, 0] > 3.0]
    if len(ahead) == 0:
        return "straight"
    far = ahead[np.argmax(np.linalg.norm(ahead, axis=1))]
    ang = np.degrees(np.arctan2(far[1], far[0]))
    return "left" if ang > 30 else "right" if ang < -30 else "straight"
