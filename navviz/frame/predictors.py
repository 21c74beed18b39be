"""Who predicts a frame's path: a trained model, or a baseline that needs no training.

Every path in navviz comes from a *predictor*, named once here: the shipped models
(``navviz.model.SHIPPED``), a ``.safetensors`` checkpoint file, a model handed in by the
caller (the evaluation's), or a baseline of ``BASELINES``. The web tool's dropdown, the
evaluation's tables, ``export-rrd --variant`` and ``costmap`` all take these names.

``geometric`` is the baseline of a precise-localization system: the drawn route, placed in
the vehicle frame with the *erroneous* pose (the instruction's centre, the vehicle heading
plus the probe's heading error; under ``gps_only`` the GPS fix and track heading), swept to
the vehicle width. It ignores a fake instruction
(a localization system follows its route). ``weak_label`` is the oracle: the frame's weak
label taken as the path (``navviz costmap --real-path``), not a predictor the tables compare.
``blank`` says nothing: every pixel as likely path as an unseen cell (the closed loop's lower
bound, ``navviz.drive``: a planner without a path).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from navviz.errors import NavvizError
from navviz.labels import geometric_path_mask
from navviz.route.localize import nearest_route_s

if TYPE_CHECKING:  # the model stage pulls in torch: imported when a model is loaded
    from navviz.frame.run import Probe
    from navviz.frame.stages import FrameStages
    from navviz.model import Predictor
    from navviz.route import Instruction

GEOMETRIC = "geometric"
WEAK_LABEL = "weak_label"
BLANK = "blank"


def geometric_prob(stages: FrameStages, frame: int, instruction: Instruction, probe: Probe) -> np.ndarray:
    """(H, W) float32 0/1: the drawn route placed with the erroneous pose (see the module).
    Under ``gps_only`` the pose is the condition's own (the GPS fix and track heading) and
    the route is searched near the route point nearest it: no precise pose, no alignment."""
    centre = np.asarray(instruction.center_xy_m, np.float64)
    own = stages.geometric_route  # a route of its own (the evaluation's --geometric-route-error)
    route_xy = stages.route_points.xy_m if own is None else own[0]
    near_s: float | None
    if probe.centre == "gps_only":
        yaw = float(instruction.heading_rad)
        near_s = None if own is not None else nearest_route_s(stages.route_points, centre, yaw)
    else:
        yaw = float(stages.pose_xyzyaw[frame, 3]) + probe.offset.yaw_rad
        near_s = float(stages.alignment.s_m[frame]) if own is None else float(own[1][frame])
    cfg = stages.label_config
    mask = geometric_path_mask(route_xy, np.array([centre[0], centre[1], yaw]),
                               stages.session.manifest.calibration, cfg.vehicle_width_m, cfg.max_distance_m,
                               near_s_m=near_s)
    return mask.astype(np.float32)


def weak_label_prob(stages: FrameStages, frame: int, instruction: Instruction, probe: Probe) -> np.ndarray:
    """(H, W) float32 0/1: the frame's weak label as the path (whatever the instruction)."""
    return stages.label(frame).path_mask.astype(np.float32)


def blank_prob(stages: FrameStages, frame: int, instruction: Instruction, probe: Probe) -> np.ndarray:
    """(H, W) float32: the cost map's prior ``p_unknown`` everywhere (no path information)."""
    h, w = stages.session.manifest.calibration.image_hw
    return np.full((h, w), stages.costmaps.config.p_unknown, np.float32)


Baseline = Callable[["FrameStages", int, "Instruction", "Probe"], np.ndarray]
BASELINES: dict[str, Baseline] = {GEOMETRIC: geometric_prob}  # compared in the tables and offered in the page
ORACLES: dict[str, Baseline] = {WEAK_LABEL: weak_label_prob}  # for looking at cost maps, not for the tables
BOUNDS: dict[str, Baseline] = {BLANK: blank_prob}  # the closed loop's lower bound (navviz.drive)


def baseline_of(name: str) -> Baseline | None:
    """The baseline, oracle or bound called ``name``; None for a network."""
    return BASELINES.get(name) or ORACLES.get(name) or BOUNDS.get(name)


def is_baseline(name: str) -> bool:
    """A predictor that is not a network (a baseline, an oracle or a bound)."""
    return baseline_of(name) is not None


class Predictors:
    """Path models by name, loaded on first use and shared (by every page of the web tool).

    ``models`` are models the caller already holds (the evaluation's), by name; other names
    are shipped models or ``.safetensors`` files.
    """

    def __init__(self, models: Mapping[str, Predictor] | None = None) -> None:
        self._loaded: dict[str, Predictor] = dict(models or {})
        self._lock = threading.Lock()

    def names(self) -> list[str]:
        """The models given or shipped with weights present, then the baselines."""
        from navviz.model import ENSEMBLES, MODELS, WEIGHTS_DIR

        def present(v: str) -> bool:
            return all((WEIGHTS_DIR / f"{m}.safetensors").is_file() for m in ENSEMBLES.get(v, (v,)))

        return list(dict.fromkeys([*self._loaded, *filter(present, MODELS), *BASELINES]))

    def default(self) -> str:
        """The shipped default model if its weights are present, else the first name."""
        from navviz.model import DEFAULT_VARIANT

        names = self.names()
        return DEFAULT_VARIANT if DEFAULT_VARIANT in names else names[0]

    def model(self, name: str) -> Predictor:
        """The network of ``name`` (a given model, a shipped one, or a checkpoint file)."""
        if is_baseline(name):
            raise NavvizError(f"{name!r} is a baseline, not a model")
        with self._lock:
            return self._load(name)

    def _load(self, name: str) -> Predictor:
        """``model`` under the lock: an ensemble loads (and shares) its members."""
        if name not in self._loaded:
            from navviz.model import ENSEMBLES, MeanPredictor, Predictor, shipped_weights

            if name in ENSEMBLES:
                self._loaded[name] = MeanPredictor([self._load(m) for m in ENSEMBLES[name]])
                return self._loaded[name]
            if name.endswith(".safetensors"):
                path = Path(name)
                if not path.is_file():
                    raise NavvizError(f"{path}: no such checkpoint")
            else:
                path = shipped_weights(name)
            self._loaded[name] = Predictor.load(path)
        return self._loaded[name]

    def display_name(self, name: str) -> str:
        """What a report or a recording calls ``name`` (a checkpoint by its file stem)."""
        return Path(name).stem if name.endswith(".safetensors") else name
