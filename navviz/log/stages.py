"""The core stages one export frame runs through, loaded once per session.

``DriveStages.load(session, config)`` loads the route points, the DTW alignment, the
instruction renderer and the model (or the geometric baseline); ``products(frame)`` runs one
frame through instruction -> path -> cost map -> metrics and returns ``FrameProducts`` for
``log_frame``. Without shipped weights for the default model, the path streams are left out
and ``missing`` says so; any other failure raises.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

import numpy as np

from navviz.costmap import build_cost_map, cost_map_mesh, plan_path, render_cost_map, trajectory_nll
from navviz.errors import NavvizError
from navviz.evaluate.metrics import PATH_THRESHOLD, cover_rate, dyaw, iou, path_mask
from navviz.labels import future_trajectory_vehicle, geometric_path_mask, weak_label
from navviz.log.recording import FrameProducts
from navviz.route import (
    Alignment,
    Instruction,
    InstructionRenderer,
    Offset,
    RoutePoints,
    frame_instruction,
    load_alignment,
    route_points,
)
from navviz.session import Session

Fake = Literal["straight", "left", "right"]
GEOMETRIC = "geometric"  # the variant name of the precise-localization baseline (no model)


@dataclass(frozen=True)
class ExportConfig:
    """What ``export_session`` logs."""

    frames: tuple[int, int] | None = None  # [start, stop) frame range; None: the whole drive
    variant: str | None = None  # shipped variant, a .safetensors checkpoint, or "geometric"; None: default if shipped
    offset_m_rad: tuple[float, float, float] = (0.0, 0.0, 0.0)  # instruction offset: lateral m, longitudinal m, yaw rad
    fake: Fake | None = None  # inject a fake instruction on every frame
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
        if self.fake not in (None, "straight", "left", "right"):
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


@dataclass
class DriveStages:
    """The stages loaded for one session (see the module docstring)."""

    session: Session
    config: ExportConfig
    route_points: RoutePoints | None = None
    alignment: Alignment | None = None
    predictor: Any = None
    renderer: InstructionRenderer | None = None
    variant: str | None = None
    missing: list[str] = field(default_factory=list)

    @classmethod
    def load(cls, session: Session, config: ExportConfig) -> DriveStages:
        st = cls(session, config)
        if not config.products:
            return st
        st.route_points = route_points(session.route, session.manifest.georef)
        st.alignment, _ = load_alignment(session.folder)
        st.renderer = InstructionRenderer.for_session(session, st.alignment.settings)
        st._load_predictor()
        return st

    def _load_predictor(self) -> None:
        variant = self.config.variant
        if variant == GEOMETRIC:
            self.variant = GEOMETRIC
            return
        from navviz.model import DEFAULT_VARIANT, Predictor, shipped_weights  # torch: only when a model runs

        if variant is not None and variant.endswith(".safetensors"):  # a checkpoint file, not a shipped name
            path = Path(variant)
            if not path.is_file():
                raise NavvizError(f"{path}: no such checkpoint")
            self.predictor, self.variant = Predictor.load(path), path.stem
            return
        name = variant or DEFAULT_VARIANT
        try:
            path = shipped_weights(name)
        except (NavvizError, FileNotFoundError, KeyError):
            if variant is not None:
                raise
            self.missing.append(f"weights of {name}")  # no default weights: log the rest without a path
            return
        self.predictor, self.variant = Predictor.load(path), name

    # -- one frame ---------------------------------------------------------------------
    def products(self, frame: int, with_mesh: bool = True) -> FrameProducts:
        """Run ``frame`` through the loaded stages."""
        if not self.config.products:
            return FrameProducts()
        out: dict[str, Any] = {}
        inst = self._instruction(frame, out)
        out["path_mask"] = weak_label(self.session, frame).path_mask
        out["human_future_xy_vehicle_m"] = future_trajectory_vehicle(self.session, frame, self.config.human_future_m)
        prob = self._path_prob(frame, inst)
        if prob is not None:
            out["path_prob"] = prob
            out.update(self._cost_map(frame, prob, with_mesh))
        out["metrics"] = self._metrics(frame, out)
        return FrameProducts(**out)

    def _instruction(self, frame: int, out: dict[str, Any]) -> Instruction:
        assert self.alignment is not None and self.renderer is not None
        lat, lon, yaw = self.config.offset_m_rad
        inst = frame_instruction(self.session, self.alignment, frame, source=self.config.source,
                                 offset=Offset(lat, lon, yaw), fake=self.config.fake, renderer=self.renderer)
        out.update(instruction_rgb=inst.image, fake=self.config.fake,
                   instruction_xy_m=np.asarray(inst.center_xy_m, np.float64),
                   aligned_xy_m=np.asarray(self.alignment.xy_m[frame], np.float64))
        return inst

    def _path_prob(self, frame: int, inst: Instruction) -> np.ndarray | None:
        if self.variant == GEOMETRIC:
            assert self.route_points is not None and self.alignment is not None
            yaw = float(self.session.pose_at_frames(np.array([frame]))[0, 3]) + self.config.offset_m_rad[2]
            pose = np.array([*np.asarray(inst.center_xy_m, float)[:2], yaw])
            mask = geometric_path_mask(self.route_points.xy_m, pose, self.session.manifest.calibration,
                                       near_s_m=float(self.alignment.s_m[frame]))
            return mask.astype(np.float32)
        if self.predictor is None:
            return None
        return np.asarray(self.predictor.predict(self.session.image(frame), inst.image), np.float32)

    def _cost_map(self, frame: int, prob: np.ndarray, with_mesh: bool) -> dict[str, Any]:
        cm = build_cost_map(prob, self.session.laser(frame), self.session.manifest.calibration)
        planned = np.asarray(plan_path(cm, self.config.fake).xy_vehicle_m)
        future = future_trajectory_vehicle(self.session, frame, 30.0)
        return {"cost_map": cm, "cost_mesh": cost_map_mesh(cm) if with_mesh else None,
                "cost_image_rgb": render_cost_map(cm, 2, future, planned),
                "planned_xy_vehicle_m": planned}

    def _metrics(self, frame: int, out: dict[str, Any]) -> dict[str, float]:
        m: dict[str, float] = {}
        prob, real = out.get("path_prob"), out.get("path_mask")
        if prob is not None and real is not None and real.any():
            pred = path_mask(prob, self.config.threshold)
            calib = self.session.manifest.calibration
            m.update(iou=iou(pred, real), cover_rate=cover_rate(pred, real), dyaw_deg=dyaw(pred, real, calib))
        cm = out.get("cost_map")
        if cm is not None:
            for dist in (5.0, 10.0):
                fut = future_trajectory_vehicle(self.session, frame, dist)
                if len(fut) > 1:
                    m[f"nll_{dist:g}m"] = float(trajectory_nll(cm, fut))
        return m
