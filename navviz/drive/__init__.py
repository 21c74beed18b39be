"""Closed-loop driving without precise localization: the simulator renders camera and laser
at the vehicle's pose, a low-cost GPS gives the fix, the instruction is cropped there, the
model predicts the path, the cost map and planner pick a path, a controller drives it; the
run is scored like a driving benchmark and written as a session."""

from navviz.drive.config import BASELINES, DriveConfig, DriveError
from navviz.drive.loop import DriveResult, run_drive
from navviz.drive.score import DriveScore, StepTruth, score_trace

__all__ = ["BASELINES", "DriveConfig", "DriveError", "DriveResult", "DriveScore", "StepTruth", "run_drive",
           "score_trace"]
