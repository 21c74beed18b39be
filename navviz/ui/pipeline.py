"""One frame as the page shows it, computed by ``navviz.frame.run_frame``.

``DriveContext`` is an opened session: its ``FrameStages`` (which cache what recent frames
computed, so a probe change or going back re-reads nothing) and what the alignment editor
keeps. ``compute_frame(ctx, frame, probe, label)`` runs the probed frame (and, in compare
mode, the three fake instructions in one batch) and returns a frozen ``FrameResult``; the
page only draws it. ``Probe`` is what the user chose in the page, in the page's units.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field, replace
from typing import Literal

import numpy as np

from navviz.costmap import CostMap
from navviz.directions import DIRECTIONS, Direction
from navviz.frame import GEOMETRIC, FrameStages, Predictors, ProbeError, frame_inputs, predict_paths, run_frame
from navviz.frame import Probe as FrameProbe
from navviz.geometry import world_to_vehicle_2d
from navviz.labels import PathLabel, cut_polyline
from navviz.route import Aligner, Alignment, Offset, RoutePoints, load_alignment
from navviz.session import LaserScan, Session

Source = Literal["route"] | Direction  # the aligned route, or a fake instruction
SOURCES: tuple[str, ...] = ("route", *DIRECTIONS)
FUTURE_SHOWN_M = 15.0  # metres of the human's future drawn in the 3D scene
_SERIALS = itertools.count(1)


@dataclass(frozen=True)
class Probe:
    """What the user asks the model: instruction source, GPS offset, model variant."""

    source: Source = "route"  # aligned route, or one of the fake instructions
    lateral_m: float = 0.0  # GPS offset to the left of the route heading, metres
    longitudinal_m: float = 0.0  # GPS offset along the route heading, metres
    heading_deg: float = 0.0  # heading offset, degrees (counter-clockwise)
    variant: str = GEOMETRIC  # who predicts the path (``navviz.frame.Predictors.names()``)
    compare: bool = False  # also predict the three fakes side by side
    centre: Literal["gps", "pose"] = "gps"  # instruction centred on the GPS fix (the paper), or the precise pose

    def __post_init__(self) -> None:
        if self.centre not in ("gps", "pose"):
            raise ProbeError(f"Probe.centre: expected gps or pose, got {self.centre!r}")
        if self.source not in SOURCES:
            raise ProbeError(f"Probe.source: expected one of {SOURCES}, got {self.source!r}")
        for name in ("lateral_m", "longitudinal_m", "heading_deg"):
            if not np.isfinite(getattr(self, name)):
                raise ProbeError(f"Probe.{name}: not finite")

    def for_frame(self, source: str | None = None) -> FrameProbe:
        """The ``navviz.frame.Probe`` of this choice (of ``source`` instead, in compare mode)."""
        src = self.source if source is None else source
        offset = Offset(self.lateral_m, self.longitudinal_m, float(np.radians(self.heading_deg)))
        return FrameProbe(self.variant, fake=None if src == "route" else src, offset=offset, centre=self.centre)  # type: ignore[arg-type]


@dataclass
class DriveContext:
    """An opened session: its frame stages, and what the alignment editor keeps."""

    stages: FrameStages
    revision: int | None  # the stored alignment's revision this context started from
    version: int = 0  # bumped when the alignment changes
    aligner: Aligner | None = None  # the route stage's incremental Aligner, made on the first edit
    serial: int = 0  # unique per opened session (cache keys; ids of freed objects are reused)

    @classmethod
    def open(cls, session: Session, predictors: Predictors | None = None, save: bool = False) -> DriveContext:
        """``save``: store a freshly computed alignment as revision 1 (the page does, so the
        editor and the Study tab's download have a file; scripts and tests read only)."""
        alignment, revision = load_alignment(session.folder, save=save)
        return cls(FrameStages.open(session, predictors, alignment), revision, serial=next(_SERIALS))

    def with_alignment(self, alignment: Alignment, revision: int | None) -> DriveContext:
        return replace(self, stages=self.stages.with_alignment(alignment), revision=revision, version=self.version + 1)

    @property
    def session(self) -> Session:
        return self.stages.session

    @property
    def alignment(self) -> Alignment:
        return self.stages.alignment

    @property
    def rp(self) -> RoutePoints:
        return self.stages.route_points

    @property
    def pose_xyzyaw(self) -> np.ndarray:
        """(N, 4) float64 precise pose at frame stamps."""
        return self.stages.pose_xyzyaw

    @property
    def gps_xy_m(self) -> np.ndarray:
        """(N, 2) float64 GPS at frame stamps."""
        return self.stages.gps_xy_m


@dataclass(frozen=True)
class FrameResult:
    """Everything drawn for one frame (vehicle frame unless named world)."""

    frame: int
    stamp_s: float
    image: np.ndarray  # (H, W, 3) uint8 RGB camera image
    sources: tuple[str, ...]  # what each instruction / path below is ("route", "left", ...)
    instructions: tuple[np.ndarray, ...]  # (S, S, 3) uint8 each
    path_probs: tuple[np.ndarray, ...]  # (H, W) float32 each, the first is the probed one
    path_masks: tuple[np.ndarray, ...]  # (H, W) bool each: the path region of each prob
    instruction_center_xy_m: np.ndarray  # (2,) world, where the instruction was centred
    real_mask: np.ndarray | None  # (H, W) bool weak label, None while not known
    scan: LaserScan
    future_vehicle_xy_m: np.ndarray  # (n, 2) the human's next FUTURE_SHOWN_M metres
    route_vehicle_xy_m: np.ndarray  # (k, 2) route points within 40 m
    cost_map: CostMap | None
    planned_vehicle_xy_m: np.ndarray | None
    metrics: dict[str, float]  # ``navviz.frame.METRICS`` and the GPS / instruction errors
    cpu_ms: dict[str, float] = field(default_factory=dict)  # CPU time of the computing thread per stage
    label_error: str | None = None  # why the frame's weak label failed, shown instead of its metrics


def route_nearby(ctx: DriveContext, frame: int, radius_m: float = 40.0) -> np.ndarray:
    """(k, 2) route points within ``radius_m`` of the vehicle, in the vehicle frame."""
    pose = ctx.pose_xyzyaw[frame]
    xy = ctx.rp.xy_m
    near = np.linalg.norm(xy - pose[:2], axis=1) <= radius_m
    return world_to_vehicle_2d(xy[near], pose[[0, 1, 3]])


def compute_frame(ctx: DriveContext, frame: int, probe: Probe, label: PathLabel | None = None) -> FrameResult:
    """The probed frame through ``run_frame`` (``label``: the frame's weak label when known,
    for IOU & co.); in compare mode the three fakes' paths too, predicted in one batch."""
    st = ctx.stages
    sources = [probe.source] + ([f for f in DIRECTIONS if f != probe.source] if probe.compare else [])
    probes = [probe.for_frame(s) for s in sources]
    c0 = time.thread_time()
    if len(probes) > 1:
        predict_paths(st, frame, probes)  # one batch; run_frame and the panes below find them cached
    batch_ms = 1000.0 * (time.thread_time() - c0)
    main = run_frame(st, frame, probes[0], label)
    cpu = dict(main.cpu_ms)
    cpu["predict"] = cpu.get("predict", 0.0) + batch_ms
    paths = predict_paths(st, frame, probes)
    inputs = frame_inputs(st, frame)
    metrics = {**main.metrics, "gps_error_m": main.gps_error_m, "instruction_error_m": main.instruction_error_m}
    return FrameResult(
        frame, float(ctx.session.frame_stamp_s[frame]), inputs.image, tuple(sources),
        tuple(p.instruction.image for p in paths), tuple(p.path_prob for p in paths),
        tuple(p.path_region for p in paths), np.asarray(main.instruction.center_xy_m, np.float64),
        None if label is None else label.path_mask, inputs.scan, cut_polyline(inputs.future_vehicle_xy_m, FUTURE_SHOWN_M),
        route_nearby(ctx, frame), main.cost_map, main.planned_vehicle_xy_m, metrics, cpu,
    )
