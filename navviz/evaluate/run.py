"""The evaluation loop: every model and the geometric baseline under every localization error.

Per evaluated frame (every ``stride``-th frame with a non-empty weak label) and per
*condition* (the instruction at the precise pose, at a sampled offset of each paper level,
or at a GPS error of ``e`` metres in a random direction), each model predicts a path; the
geometric baseline instead places the drawn route with the erroneous pose. Each gets
IOU / cover_rate / dyaw against the weak label and the trajectory NLL over 5 m and 10 m
of its cost map. Junction frames also get the instruction-compliance probe. Each frame also
scores ``label_ceiling`` for every network input size among the models: what a perfect
network of that size would get, the ceiling its resolution sets.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from navviz.costmap import CostMapBuilder, CostMapConfig, trajectory_nll
from navviz.errors import NavvizError
from navviz.evaluate.likelihood import step_nll
from navviz.evaluate.metrics import (
    PATH_THRESHOLD,
    cover_misses,
    cover_rate,
    dyaw,
    iou,
    label_ceiling,
    path_mask,
    turn_direction,
)
from navviz.labels import LabelConfig, future_trajectory_vehicle, geometric_path_mask, weak_label
from navviz.model import Predictor
from navviz.model.baselines import trivial_predictors
from navviz.route import (
    InstructionConfig,
    InstructionRenderer,
    Offset,
    apply_offset,
    frame_instruction,
    load_alignment,
    sample_offset,
    session_route_points,
)
from navviz.route.junctions import graph_probes
from navviz.route.localize import nearest_route_s
from navviz.session import Session

GEOMETRIC = "geometric"


@dataclass(frozen=True)
class EvalConfig:
    """What the evaluation measures and on how many frames."""

    stride: int = 10  # evaluate every stride-th frame
    max_frames: int | None = None  # cap on evaluated frames per session (None: all)
    gps_errors_m: tuple[float, ...] = (0.0, 1.0, 2.5, 4.0, 8.0)  # Table III and the IOU curve
    curve_errors_m: tuple[float, ...] = (0.0, 1.0, 2.0, 2.5, 3.0, 4.0, 6.0, 8.0)
    threshold: float = PATH_THRESHOLD  # path probability above which a pixel is path (then ``path_mask``)
    seed: int = 0  # offsets are sampled from this seed, so every model sees the same ones
    compliance: bool = True
    # the honest-evaluation additions (issue 18), off by default so the legacy report reproduces:
    # the gps_only condition, nll_norm_5m / nll_norm_10m, and the trivial baselines beside the models
    honest: bool = False
    instruction_style: str = "ahead"  # "ahead" (what the shipped weights know) or "whole" (navviz.route.instruction)
    default_model: str | None = None  # the model blank_instruction wraps (None: navviz.model.DEFAULT_VARIANT if given)
    # the geometric baseline's route: None = the session's drawn route (the instruction's, with the
    # drawing error the drive was simulated with); a number = the driven path redrawn with that RMS error
    geometric_route_error_m: float | None = None

    def __post_init__(self) -> None:
        if self.stride < 1:
            raise ValueError("stride must be >= 1")
        if not 0.0 < self.threshold < 1.0:
            raise ValueError("threshold must lie in (0, 1)")


@dataclass(frozen=True)
class Condition:
    """One localization condition: a name, its group and the pose offset it applies."""

    name: str  # e.g. "precise", "minor", "gps_2.5m", "gps_only"
    group: str  # "precise" | "level" | "gps" | "gps_only"
    offset: Offset
    source: str = "pose"  # where the crop is placed: the precise pose (+ offset) or "gps_only"


@dataclass
class Records:
    """Per-frame measurements: ``rows`` of dicts (model, condition, frame, metrics)."""

    rows: list[dict] = field(default_factory=list)
    compliance: list[dict] = field(default_factory=list)
    ceiling: list[dict] = field(default_factory=list)  # per frame and network input size: ``label_ceiling``'s metrics
    default_model: str | None = None  # honest evaluation: the model the trivial baselines stand beside


def conditions_for_frame(cfg: EvalConfig, rng: np.random.Generator) -> list[Condition]:
    """The precise pose, one sampled offset per paper level, and each GPS error in a random direction."""
    out = [Condition("precise", "precise", Offset(0.0, 0.0, 0.0))]
    for level in ("minor", "moderate", "hard"):
        out.append(Condition(level, "level", sample_offset(level, rng)))
    for e in sorted(set(cfg.gps_errors_m) | set(cfg.curve_errors_m)):
        if e == 0.0:
            continue
        a = rng.uniform(0, 2 * np.pi)
        out.append(Condition(f"gps_{e:g}m", "gps", Offset(e * np.cos(a), e * np.sin(a), 0.0)))
    if cfg.honest:
        out.append(Condition("gps_only", "gps_only", Offset(), "gps_only"))
    return out


def geometric_path(session: Session, frame: int, route_xy_m: np.ndarray, s_m: float | None, offset: Offset,
                   label_cfg: LabelConfig, pose_xy_yaw: tuple[np.ndarray, float] | None = None) -> np.ndarray:
    """The baseline of a precise-localization system: the drawn route ahead, placed with the
    erroneous pose (true pose + ``offset``, or ``pose_xy_yaw`` when the condition gives its
    own, e.g. the GPS fix and track heading), swept to the vehicle width: (H, W) bool."""
    if pose_xy_yaw is None:
        x, y, _, yaw = session.pose_at_frames(np.array([frame]))[0]
        xy, heading = apply_offset(np.array([x, y]), yaw, offset)
    else:
        xy, heading = pose_xy_yaw
    return geometric_path_mask(route_xy_m, np.array([xy[0], xy[1], heading]), session.manifest.calibration,
                               label_cfg.vehicle_width_m, label_cfg.max_distance_m, near_s_m=s_m)


def geometric_route(session: Session, error_m: float, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A route for the geometric baseline drawn with a chosen error: the driven path (precise
    poses) displaced sideways by a smooth error of RMS ``error_m`` (the simulator's drawing
    model, ``navviz.sim.mapdraw.smooth_error``); ``(xy (N, 2), arc length at each frame (N,))``."""
    from navviz.sim.mapdraw import smooth_error

    pose = session.pose_at_frames()
    xy = pose[:, :2]
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    off = smooth_error(s, error_m, np.random.default_rng([seed, 23])) if error_m > 0 else np.zeros_like(s)
    return xy + off[:, None] * np.stack([-np.sin(pose[:, 3]), np.cos(pose[:, 3])], 1), s


def frame_metrics(pred: np.ndarray, real: np.ndarray, blocked: bool, cost_map, fut5: np.ndarray,
                  fut10: np.ndarray, calib, seen: np.ndarray | None = None) -> dict:
    """The path metrics of one prediction; ``blocked``: the weak label ends at a laser obstacle
    (so a centre line beyond it runs into the obstacle), else at its length limit or the drive's end.
    ``seen``: the cells the camera sees; given, the normalised likelihood ``nll_norm_*`` is added."""
    beyond, within = cover_misses(pred, real)
    extra = {} if seen is None else {
        f"nll_norm_{d}": step_nll(cost_map.potential, seen, fut, cost_map.grid, cost_map.config.eps)
        for d, fut in (("5m", fut5), ("10m", fut10))}
    return {**extra,
        "iou": iou(pred, real),
        "cover_rate": cover_rate(pred, real),
        "miss_beyond": beyond,
        "miss_beyond_obstacle": beyond if blocked else 0.0 * beyond,  # 0, or NaN with beyond
        "miss_beyond_limit": 0.0 * beyond if blocked else beyond,
        "miss_within": within,
        "dyaw_deg": dyaw(pred, real, calib),
        "nll_5m": trajectory_nll(cost_map, fut5) if len(fut5) else float("nan"),
        "nll_10m": trajectory_nll(cost_map, fut10) if len(fut10) else float("nan"),
    }


def evaluate_frame(session: Session, alignment, rp, frame: int, models: dict[str, Predictor], cfg: EvalConfig,
                   rng: np.random.Generator, label_cfg: LabelConfig, renderer: InstructionRenderer,
                   costmaps: CostMapBuilder, geo_route: tuple[np.ndarray, np.ndarray] | None = None,
                   ) -> tuple[list[dict], list[dict]]:
    """All rows of one frame: every model and the geometric baseline under every condition;
    and the resolution ceiling of each network input size among the models. ``geo_route``:
    the geometric baseline's own route (``geometric_route``), else the drawn one."""
    label = weak_label(session, frame, label_cfg)
    real = label.path_mask
    if not real.any():
        return [], []
    calib = session.manifest.calibration
    ceiling = []
    for hw in sorted({tuple(m.input_hw) for m in models.values() if m.input_hw is not None}):
        best = path_mask(label_ceiling(real, hw), cfg.threshold)
        ceiling.append({"session": session.name, "input_hw": f"{hw[0]}x{hw[1]}", "frame": frame, "iou": iou(best, real),
                        "cover_rate": cover_rate(best, real), "dyaw_deg": dyaw(best, real, calib)})
    image, scan = session.image(frame), session.laser(frame)
    # evenly spaced at the grid's cell size, so a stop does not weigh one cell many times
    cell_m = costmaps.config.grid.cell_m
    fut5 = future_trajectory_vehicle(session, frame, 5.0, spacing_m=cell_m)
    fut10 = future_trajectory_vehicle(session, frame, 10.0, spacing_m=cell_m)
    conds = conditions_for_frame(cfg, rng)
    insts = [frame_instruction(session, alignment, frame, renderer.config, source=c.source,
                               offset=None if c.source == "gps_only" else c.offset, renderer=renderer) for c in conds]
    seen = costmaps.projection.visible if cfg.honest else None  # nll_norm: the blind zone is not filled
    rows = []
    for name, model in models.items():
        probs = model.predict_batch(np.repeat(image[None], len(conds), 0), np.stack([i.image for i in insts]))
        for c, prob in zip(conds, probs):
            cm = costmaps.build(prob, scan)
            rows.append({"session": session.name, "model": name, "condition": c.name, "group": c.group, "frame": frame,
                         **frame_metrics(path_mask(prob, cfg.threshold), real, label.blocked, cm, fut5, fut10, calib,
                                         seen)})
    for c, inst in zip(conds, insts):
        own = (inst.center_xy_m, inst.heading_rad) if c.source == "gps_only" else None
        if geo_route is not None:  # its own route; under gps_only the nearest pass (no alignment)
            route_xy, s_m = geo_route[0], None if own is not None else float(geo_route[1][frame])
        else:
            route_xy = rp.xy_m
            s_m = float(alignment.s_m[frame]) if own is None else nearest_route_s(rp, *own)
        geo = geometric_path(session, frame, route_xy, s_m, c.offset, label_cfg, own)
        cm = costmaps.build(geo.astype(np.float32), scan)
        rows.append({"session": session.name, "model": GEOMETRIC, "condition": c.name, "group": c.group, "frame": frame,
                     **frame_metrics(geo, real, label.blocked, cm, fut5, fut10, calib, seen)})
    return rows, ceiling


def compliance_rows(session: Session, alignment, models: dict[str, Predictor],
                    renderer: InstructionRenderer, threshold: float = PATH_THRESHOLD) -> list[dict]:
    """At each junction of the drive's truth (else of the map's road graph, an OSM map),
    inject every possible fake and check the turn taken."""
    path = session.folder / "truth" / "junctions.json"
    if path.is_file():
        probes = json.loads(path.read_text())
    elif renderer.graph_junctions is not None:
        probes = graph_probes(session.pose_at_frames()[:, [0, 1, 3]], renderer.graph_junctions)
    else:
        return []
    calib = session.manifest.calibration
    rows = []
    for j in probes:
        f = int(j["frame"])
        if not 0 <= f < session.num_frames:
            continue
        image = session.image(f)
        for opt in j["options"]:
            inst = frame_instruction(session, alignment, f, renderer.config, source="pose", fake=opt,
                                     renderer=renderer).image
            for name, model in models.items():
                got = turn_direction(path_mask(model.predict(image, inst), threshold), calib)
                rows.append({"session": session.name, "model": name, "frame": f, "told": opt, "went": got, "ok": got == opt})
    return rows


def default_model_of(models: dict, cfg: EvalConfig) -> str | None:
    """The model the trivial baselines stand beside (``blank_instruction`` wraps it)."""
    from navviz.model import DEFAULT_VARIANT

    name = cfg.default_model or (DEFAULT_VARIANT if DEFAULT_VARIANT in models else next(iter(models), None))
    if name is not None and name not in models:
        raise NavvizError(f"default model {name!r} is not among the evaluated models {sorted(models)}")
    return name


def honest_baselines(models: dict, cfg: EvalConfig, session: Session, inst_cfg: InstructionConfig) -> dict:
    """The trivial baselines for one drive's camera (none unless ``cfg.honest``)."""
    name = default_model_of(models, cfg) if cfg.honest else None
    if name is None:
        return {}
    return trivial_predictors(models[name], session.manifest.calibration, inst_cfg)


def evaluate_sessions(folders: list[Path], models: dict[str, Predictor], cfg: EvalConfig = EvalConfig()) -> Records:
    """Run the whole evaluation over test sessions; returns the raw per-frame records."""
    rec = Records()
    label_cfg, inst_cfg, cm_cfg = LabelConfig(), InstructionConfig(style=cfg.instruction_style), CostMapConfig()
    rng = np.random.default_rng(cfg.seed)
    for folder in folders:
        session = Session.open(folder)
        alignment, _ = load_alignment(folder)
        rp = session_route_points(session, alignment.settings)
        renderer = InstructionRenderer.for_session(session, alignment.settings, inst_cfg)
        costmaps = CostMapBuilder(session.manifest.calibration, cm_cfg)
        session_models = {**models, **honest_baselines(models, cfg, session, inst_cfg)}
        geo = None if cfg.geometric_route_error_m is None else geometric_route(session, cfg.geometric_route_error_m,
                                                                                cfg.seed)
        rec.default_model = default_model_of(models, cfg) if cfg.honest else None
        frames = list(range(0, session.num_frames, cfg.stride))
        if cfg.max_frames is not None:
            frames = frames[: cfg.max_frames]
        for f in tqdm(frames, desc=f"evaluate {session.name}", unit="frame"):
            rows, ceiling = evaluate_frame(session, alignment, rp, f, session_models, cfg, rng, label_cfg, renderer,
                                           costmaps, geo)
            rec.rows += rows
            rec.ceiling += ceiling
        if cfg.compliance:
            rec.compliance += compliance_rows(session, alignment, session_models, renderer, cfg.threshold)
    if not rec.rows:
        raise NavvizError("evaluation found no frame with a path label; is the drive empty?")
    return rec
