"""The core stages one export frame runs through: ``navviz.frame.run_frame``, loaded once.

``DriveStages.load(session, config)`` opens the session's ``FrameStages`` and resolves the
predictor (a shipped model, a checkpoint, or a baseline such as ``geometric``);
``products(frame)`` runs the frame for the export's ``Probe`` and turns the result into a
``LoggedFrame`` (``logged_frame``, which the web tool's record toggle uses too). Without
shipped weights for the default model, the path streams are left out and ``missing`` says
so; any other failure raises.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from navviz.costmap import cost_map_mesh, render_cost_map
from navviz.directions import DIRECTIONS, Direction
from navviz.errors import NavvizError
from navviz.frame import FrameProducts, FrameStages, Predictors, Probe, frame_instruction_of, is_baseline, run_frame
from navviz.labels import cut_polyline
from navviz.log.recording import LoggedFrame
from navviz.model.path import PATH_THRESHOLD
from navviz.route import Offset
from navviz.session import Session


@dataclass(frozen=True)
class ExportConfig:
    """What ``export_session`` logs."""

    frames: tuple[int, int] | None = None  # [start, stop) frame range; None: the whole drive
    variant: str | None = None  # shipped variant, a .safetensors checkpoint, or "geometric"; None: default if shipped
    offset_m_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)  # instruction offset: lateral m, longitudinal m, yaw rad
    fake: Direction | None = None  # inject a fake instruction on every frame
    source: Literal["gps", "pose"] = "gps"  # where the instruction is centred (the paper: the noisy GPS)
    laser_stride: int = 1  # log every k-th laser point (1: all)
    map_in_3d: bool = True  # lay the plan-view map on the ground in the 3D view
    products: bool = True  # run the stages (instruction, prediction, cost map, metrics); False: sensors only
    human_future_m: float = 10.0  # metres of the driver's future trajectory logged per frame
    threshold: float = PATH_THRESHOLD  # path probability above which a pixel counts as path (metrics, via path_mask)
    mesh_every: int = 1  # log the cost-map 3D mesh on every k-th frame (it is the biggest stream)
    mesh_stride: int = 3  # ... on every k-th grid row and column (1: every cell; 3: ~0.1 MB a frame)
    flush_every: int = 20  # wait for the sink every k frames: without it the writer's queue grows with the drive

    def __post_init__(self) -> None:
        if self.frames is not None:
            a, b = self.frames
            if not 0 <= a < b:
                raise NavvizError(f"ExportConfig.frames: expected 0 <= A < B, got {a}:{b}")
        if self.fake is not None and self.fake not in DIRECTIONS:
            raise NavvizError(f"ExportConfig.fake: expected straight, left or right, got {self.fake!r}")
        if self.source not in ("gps", "pose"):
            raise NavvizError(f"ExportConfig.source: expected gps or pose, got {self.source!r}")
        if len(self.offset_m_rad) != 3 or not all(np.isfinite(v) for v in self.offset_m_rad):
            raise NavvizError(f"ExportConfig.offset_m_rad: expected 3 finite numbers, got {self.offset_m_rad}")
        for name in ("laser_stride", "mesh_every", "mesh_stride", "flush_every"):
            if int(getattr(self, name)) < 1:
                raise NavvizError(f"ExportConfig.{name}: must be >= 1")
        if not self.human_future_m > 0 or not 0 < self.threshold < 1:
            raise NavvizError("ExportConfig: human_future_m must be > 0 and threshold in (0, 1)")

    def frame_range(self, num_frames: int) -> range:
        """The frames to export, clipped to the drive."""
        if self.frames is None:
            return range(num_frames)
        a, b = self.frames
        if a >= num_frames:
            raise NavvizError(f"--frames {a}:{b}: the drive has only {num_frames} frames")
        return range(a, min(b, num_frames))


def logged_frame(products: FrameProducts, human_future_m: float = 10.0, with_mesh: bool = False,
                 cost_image: bool = False, aligned_xy_m: np.ndarray | None = None) -> LoggedFrame:
    """What ``log_frame`` logs of one ``run_frame`` result (the weak label as the real path)."""
    cm, planned = products.cost_map, products.planned_vehicle_xy_m
    future = products.inputs.future_vehicle_xy_m
    inst = products.instruction
    return LoggedFrame(
        instruction_rgb=inst.image, fake=products.probe.fake, instruction_xy_m=np.asarray(inst.center_xy_m, np.float64),
        aligned_xy_m=aligned_xy_m, path_prob=products.path_prob,
        path_mask=None if products.label is None else products.label.path_mask, cost_map=cm,
        cost_mesh=cost_map_mesh(cm) if with_mesh else None,
        cost_image_rgb=render_cost_map(cm, 2, future, planned) if cost_image else None,
        human_future_xy_vehicle_m=cut_polyline(future, human_future_m), planned_xy_vehicle_m=planned,
        metrics=dict(products.metrics))


@dataclass
class DriveStages:
    """The stages loaded for one session (see the module docstring)."""

    session: Session
    config: ExportConfig
    frame_stages: FrameStages | None = None
    predictor: str | None = None  # what predicts the path (None: nothing, see ``missing``)
    variant: str | None = None  # its display name (a checkpoint by its file stem)
    missing: list[str] = field(default_factory=list)

    @classmethod
    def load(cls, session: Session, config: ExportConfig) -> DriveStages:
        st = cls(session, config)
        if not config.products:
            return st
        predictors = Predictors()
        st.frame_stages = FrameStages.open(session, predictors, threshold=config.threshold)
        st.predictor = st._resolve(predictors)
        st.variant = None if st.predictor is None else predictors.display_name(st.predictor)
        return st

    def _resolve(self, predictors: Predictors) -> str | None:
        """The predictor's name (loading its model now, so a bad name fails before logging)."""
        from navviz.model import DEFAULT_VARIANT

        name = self.config.variant or DEFAULT_VARIANT
        if is_baseline(name):
            return name
        try:
            predictors.model(name)
        except (NavvizError, FileNotFoundError, KeyError):
            if self.config.variant is not None:
                raise
            self.missing.append(f"weights of {name}")  # no default weights: log the rest without a path
            return None
        return name

    @property
    def probe(self) -> Probe:
        lat, lon, yaw = self.config.offset_m_rad
        return Probe(self.predictor or "geometric", fake=self.config.fake, offset=Offset(lat, lon, yaw),
                     centre=self.config.source, plan=None)

    # -- one frame ---------------------------------------------------------------------
    def products(self, frame: int, with_mesh: bool = True) -> LoggedFrame:
        """Run ``frame`` through the loaded stages."""
        st = self.frame_stages
        if st is None:
            return LoggedFrame()
        aligned = np.asarray(st.alignment.xy_m[frame], np.float64)
        label = st.label(frame)
        if self.predictor is None:  # no model: the instruction and the real path only
            inst = frame_instruction_of(st, frame, self.probe)
            return LoggedFrame(instruction_rgb=inst.image, fake=self.config.fake, aligned_xy_m=aligned,
                               instruction_xy_m=np.asarray(inst.center_xy_m, np.float64), path_mask=label.path_mask)
        products = run_frame(st, frame, self.probe, label)
        return logged_frame(products, self.config.human_future_m, with_mesh, cost_image=True, aligned_xy_m=aligned)
