"""Closed-loop driving without precise localization: the simulator renders camera and laser
at the vehicle's pose, a low-cost GPS gives the fix, the instruction is cropped there, the
model predicts the path, the cost map and planner pick a path, a controller drives it; the
run is scored like a driving benchmark and written as a session."""

from typing import Any

from navviz.drive.config import BASELINES, DriveConfig, DriveError

# The loop imports torch and the simulator: loaded on first use, so the CLI (which reads
# DriveConfig's defaults for its --help) starts without them.
_LAZY = {"DriveResult": "navviz.drive.loop", "run_drive": "navviz.drive.loop", "DriveScore": "navviz.drive.score",
         "StepTruth": "navviz.drive.score", "score_trace": "navviz.drive.score"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'navviz.drive' has no attribute {name!r}")


__all__ = ["BASELINES", "DriveConfig", "DriveError", "DriveResult", "DriveScore", "StepTruth", "run_drive",
           "score_trace"]
