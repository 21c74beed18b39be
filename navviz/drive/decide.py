"""Who drives a closed-loop run, as a predictor and a ``Probe`` of the one per-frame pipeline.

The loop's per-step work (instruction -> path probability -> cost map -> the planner's path)
is ``navviz.frame.run_frame`` on the run's live session (``navviz.drive.live``); this module
only says which predictor and probe a ``DriveConfig`` asks for:

- a network: a shipped model or ensemble, or ``<weights>/<model>.safetensors`` (``--weights``), with the
  instruction cropped at the position estimate (``--localization gps``) or the precise pose;
- ``geometric``: the drawn route placed at the position estimate with the vehicle's heading
  (``navviz.frame.predictors``: what a precise-localization stack does with bad localization);
- ``oracle``: the same predictor with the precise pose and the true lane path (upper bound);
- ``blank``: no path information (lower bound).
"""

from __future__ import annotations

import json
from pathlib import Path

from navviz import model as _model
from navviz.drive.config import BASELINES, DriveConfig, DriveError
from navviz.frame import BLANK, GEOMETRIC, Probe
from navviz.route.instruction import STYLES


def weights_path(name: str, weights: str | None) -> Path | None:
    """The checkpoint of network ``name`` in the folder ``weights`` (None: a shipped one)."""
    return None if weights is None else Path(weights) / f"{name}.safetensors"


def check_model(name: str, weights: str | None = None) -> None:
    """DriveError unless ``name`` is a baseline, a shipped model whose weights are present, or
    (with ``weights``) a checkpoint in that folder."""
    if name in BASELINES:
        return
    if name in _model.ENSEMBLES:
        if weights is not None:
            raise DriveError(f"--model {name!r} is an ensemble of the shipped {', '.join(_model.ENSEMBLES[name])}: "
                             "it takes no --weights (name one network of the folder instead)")
        for member in _model.ENSEMBLES[name]:
            _model.shipped_weights(member)  # raises CheckpointError naming the missing file
        return
    path = weights_path(name, weights)
    if path is not None:
        if not path.is_file():
            raise DriveError(f"{path}: no weights for model {name!r}")
        return
    if name not in _model.MODELS:
        raise DriveError(f"--model {name!r} is not a shipped model; choose one of "
                         f"{', '.join((*_model.MODELS, *BASELINES))}")
    _model.shipped_weights(name)  # raises CheckpointError naming the missing file


def model_style(name: str, weights: str | None) -> str:
    """The instruction style network ``name`` was trained on: ``instruction_style`` of the JSON
    beside its checkpoint (``navviz.model.ship`` writes it), else "ahead" (the shipped weights;
    the baselines draw no instruction of their own)."""
    if name in BASELINES:
        return "ahead"
    if name in _model.ENSEMBLES:
        styles = {model_style(m, None) for m in _model.ENSEMBLES[name]}
        if len(styles) > 1:
            raise DriveError(f"ensemble {name!r}: its members know different instruction styles {sorted(styles)}")
        return styles.pop()
    path = weights_path(name, weights) or (_model.WEIGHTS_DIR / f"{name}.safetensors")
    meta = path.with_suffix(".json")
    try:
        style = json.loads(meta.read_text()).get("instruction_style", "ahead") if meta.is_file() else "ahead"
    except (OSError, ValueError, AttributeError) as exc:
        raise DriveError(f"{meta}: unreadable model description ({exc})") from None
    if style not in STYLES:
        raise DriveError(f"{meta}: unknown instruction_style {style!r}")
    return str(style)


def predictor_name(config: DriveConfig) -> str:
    """The ``navviz.frame.Predictors`` name of the run's predictor."""
    if config.model in ("geometric", "oracle"):
        return GEOMETRIC
    if config.model == "blank":
        return BLANK
    path = weights_path(config.model, config.weights)
    return config.model if path is None else str(path)


def drive_probe(config: DriveConfig) -> Probe:
    """The probe of every step: the predictor, and where the instruction (and the geometric
    route) is placed: the position estimate, or the precise pose (``oracle``, ``--localization pose``)."""
    pose = config.model == "oracle" or config.localization == "pose"
    return Probe(variant=predictor_name(config), centre="pose" if pose else "gps")
