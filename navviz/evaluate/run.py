"""The evaluation loop: every model and every baseline under every localization error.

Per evaluated frame (every ``stride``-th frame with a non-empty weak label) and per
*condition* (the instruction at the precise pose, at a sampled offset of each paper level,
or at a GPS error of ``e`` metres in a random direction), each predictor (the models and
the baselines of ``navviz.frame.BASELINES``, e.g. ``geometric``: the drawn route placed with
the erroneous pose) goes through ``navviz.frame.run_frame``, so each row holds the same
metrics the web tool shows and the Rerun export logs. Junction frames also get the
instruction-compliance probe. Each frame also scores ``label_ceiling`` for every network
input size among the models: what a perfect network of that size would get.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from navviz.errors import NavvizError
from navviz.evaluate.metrics import PATH_THRESHOLD, cover_rate, dyaw, iou, label_ceiling, path_mask, turn_direction
from navviz.frame import BASELINES, FrameStages, Predictors, Probe, is_baseline, predict_paths, run_frame
from navviz.frame.predictors import GEOMETRIC
from navviz.model import Predictor
from navviz.model.baselines import trivial_predictors
from navviz.route import InstructionConfig, Offset, sample_offset
from navviz.route.junctions import graph_probes
from navviz.session import Session

__all__ = ["GEOMETRIC", "Condition", "EvalConfig", "EvalConfigError", "Records", "compliance_rows",
           "conditions_for_frame", "evaluate_frame", "evaluate_sessions"]


class EvalConfigError(NavvizError):
    """An evaluation setting out of range (``navviz evaluate`` prints it in one line)."""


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
            raise EvalConfigError(f"stride must be >= 1, got {self.stride}")
        if self.max_frames is not None and self.max_frames < 1:
            raise EvalConfigError(f"max_frames must be >= 1, got {self.max_frames}")
        if not 0.0 < self.threshold < 1.0:
            raise EvalConfigError(f"threshold must lie in (0, 1), got {self.threshold}")
        if any(not np.isfinite(e) or e < 0 for e in (*self.gps_errors_m, *self.curve_errors_m)):
            raise EvalConfigError("GPS errors must be finite and >= 0 metres")


@dataclass(frozen=True)
class Condition:
    """One localization condition: a name, its group and the pose offset it applies."""

    name: str  # e.g. "precise", "minor", "gps_2.5m", "gps_only"
    group: str  # "precise" | "level" | "gps" | "gps_only"
    offset: Offset
    source: str = "pose"  # where the crop is placed: the precise pose (+ offset) or "gps_only"

    def probe(self, variant: str, fake: str | None = None) -> Probe:
        """The ``navviz.frame.Probe`` of this condition for ``variant``."""
        centre = "gps_only" if self.source == "gps_only" else "pose"
        return Probe(variant, fake=fake, offset=Offset() if centre == "gps_only" else self.offset, centre=centre)  # type: ignore[arg-type]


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


def evaluate_frame(stages: FrameStages, frame: int, names: list[str], cfg: EvalConfig,
                   rng: np.random.Generator) -> tuple[list[dict], list[dict]]:
    """All rows of one frame: every predictor in ``names`` (models and baselines) under every
    condition, through ``run_frame`` with the instruction at the precise pose plus the
    condition's offset; and the resolution ceiling of each network input size among them."""
    session = stages.session
    label = stages.label(frame)
    real = label.path_mask
    if not real.any():
        return [], []
    calib = session.manifest.calibration
    ceiling = []
    hws = {stages.predictors.model(n).input_hw for n in names if not is_baseline(n)}
    for hw in sorted(tuple(hw) for hw in hws if hw is not None):  # (a trivial baseline has no input size)
        best = path_mask(label_ceiling(real, hw), cfg.threshold)
        ceiling.append({"session": session.name, "input_hw": f"{hw[0]}x{hw[1]}", "frame": frame, "iou": iou(best, real),
                        "cover_rate": cover_rate(best, real), "dyaw_deg": dyaw(best, real, calib)})
    conds = conditions_for_frame(cfg, rng)
    rows = []
    for name in names:
        probes = [c.probe(name) for c in conds]
        predict_paths(stages, frame, probes)  # a model answers all conditions in one batch
        for c, probe in zip(conds, probes, strict=True):
            products = run_frame(stages, frame, probe, label, plan=False)
            rows.append({"session": session.name, "model": name, "condition": c.name, "group": c.group,
                         "frame": frame, **products.metrics})
    return rows, ceiling


def compliance_rows(stages: FrameStages, names: list[str]) -> list[dict]:
    """At each junction of the drive's truth (else of the map's road graph, an OSM map),
    inject every possible fake and check the turn each model's path region takes (the
    baselines follow the route, not the instruction)."""
    session = stages.session
    path = session.folder / "truth" / "junctions.json"
    if path.is_file():
        probes = json.loads(path.read_text())
    elif stages.renderer.graph_junctions is not None:
        probes = graph_probes(session.pose_at_frames()[:, [0, 1, 3]], stages.renderer.graph_junctions)
    else:
        return []
    calib = session.manifest.calibration
    rows = []
    for j in probes:
        f = int(j["frame"])
        if not 0 <= f < session.num_frames:
            continue
        for name in names:  # one batch per model and junction: every option at once
            paths = predict_paths(stages, f, [Probe(name, fake=opt, centre="pose") for opt in j["options"]])
            for opt, fp in zip(j["options"], paths, strict=True):
                got = turn_direction(fp.path_region, calib)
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
    """Run the whole evaluation over test sessions (``models``, the trivial baselines when
    ``cfg.honest``, and every baseline of ``navviz.frame.BASELINES``); returns the raw
    per-frame records."""
    rec = Records()
    rng = np.random.default_rng(cfg.seed)
    inst_cfg = InstructionConfig(style=cfg.instruction_style)
    for folder in folders:
        session = Session.open(folder)
        session_models = {**models, **honest_baselines(models, cfg, session, inst_cfg)}
        rec.default_model = default_model_of(models, cfg) if cfg.honest else None
        stages = FrameStages.open(session, Predictors(session_models), threshold=cfg.threshold,
                                  instruction_config=inst_cfg, normalised_nll=cfg.honest)
        if cfg.geometric_route_error_m is not None:
            stages.geometric_route = geometric_route(session, cfg.geometric_route_error_m, cfg.seed)
        names = [*session_models, *BASELINES]
        frames = list(range(0, session.num_frames, cfg.stride))
        if cfg.max_frames is not None:
            frames = frames[: cfg.max_frames]
        for f in tqdm(frames, desc=f"evaluate {session.name}", unit="frame"):
            rows, ceiling = evaluate_frame(stages, f, names, cfg, rng)
            rec.rows += rows
            rec.ceiling += ceiling
        if cfg.compliance:
            rec.compliance += compliance_rows(stages, list(session_models))
    if not rec.rows:
        raise NavvizError("evaluation found no frame with a path label; is the drive empty?")
    return rec
