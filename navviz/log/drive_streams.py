"""The decisions of a closed-loop run (``navviz drive``) in a Rerun recording: the path the
planner chose, where the vehicle thought it was, its command, and the run's events."""

from __future__ import annotations

import numpy as np
import rerun as rr

from navviz.drive.record import DriveStreams
from navviz.log import streams as S

DRIVE_PLAN = "world/vehicle/drive_plan"
DRIVE_ESTIMATE = "world/drive/estimate"
DRIVE_METRICS = "metrics/drive"


def log_drive_frame(rec: rr.RecordingStream, drive: DriveStreams, frame: int) -> None:
    """One session frame's decisions (at the recording's current time)."""
    xy = drive.plan(frame)
    if len(xy) >= 2:
        pts = np.concatenate([xy, np.full((len(xy), 1), 0.1)], 1).astype(np.float32)
        rec.log(DRIVE_PLAN, rr.LineStrips3D([pts], colors=[(255, 140, 0)], radii=0.15))
    else:
        rec.log(DRIVE_PLAN, rr.Clear(recursive=False))
    est = drive.estimate_xy_m[frame]
    rec.log(DRIVE_ESTIMATE, rr.Points3D([[est[0], est[1], 0.3]], colors=[(230, 60, 40)], radii=0.5,
                                        labels=["estimate"]))
    v, k = drive.command[frame]
    S.log_metrics(rec, {"command_speed_mps": v, "command_curvature_1pm": k,
                        "plan_stop_m": drive.plan_info[frame, 1]}, prefix=DRIVE_METRICS)
    for ev in drive.events:
        if ev["frame"] == frame:
            fields = {k: v for k, v in ev.items() if k not in ("kind", "frame", "step")}
            S.log_event(rec, f"drive_{ev['kind']}", **fields)
