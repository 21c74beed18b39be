"""A drive's cost maps and plans scored frame by frame through ``run_frame``.

For ``navviz costmap --drive``: per frame the trajectory NLL over 5 m and 10 m (the
``run_frame`` metrics), the planner's deviation from the human's next 10 m, its clearance
and where it stops before an obstacle.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

import numpy as np

from navviz.costmap import path_deviation
from navviz.costmap.drive import DriveReport
from navviz.frame.run import Probe, run_frame
from navviz.frame.stages import FrameStages


def score_drive(stages: FrameStages, frames: Iterable[int], probe_of: Callable[[int], Probe]) -> DriveReport:
    """``run_frame`` on each of ``frames`` with ``probe_of(frame)`` (the planner plans too)."""
    frames_arr = np.asarray(list(frames), dtype=np.int64)
    rows = []
    for i in frames_arr:
        p = run_frame(stages, int(i), probe_of(int(i)))
        plan = p.plan
        assert plan is not None  # run_frame plans by default
        dev = path_deviation(plan.xy_vehicle_m, p.inputs.nll_futures[10.0])
        rows.append((p.metrics["nll_5m"], p.metrics["nll_10m"], dev[5.0], dev[10.0], plan.min_clearance_m,
                     plan.clear, np.nan if plan.stop_m is None else plan.stop_m))
    a = np.array(rows, dtype=np.float64).reshape(-1, 7)
    return DriveReport(frames_arr, a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5].astype(bool), a[:, 6])
