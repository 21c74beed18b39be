"""One frame through the core as the page computes it (real stages, a tiny drive)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from factories import write_tiny_session

from navviz.session import Session
from navviz.ui.labelcache import LabelCache
from navviz.ui.pipeline import DriveContext, Probe, compute_frame
from navviz.ui.seams import Predictors


def test_frame_result_follows_the_probe(tmp_path: Path) -> None:
    ctx = DriveContext.open(Session.open(write_tiny_session(tmp_path / "d", frames=30, h=64, w=96)))
    pr = Predictors()
    assert "geometric" in pr.variants()
    model = compute_frame(ctx, 5, Probe(variant=pr.default()), pr)  # the default (shipped model when present)
    assert model.path_probs[0].shape == (64, 96) and 0 <= model.path_probs[0].min() <= model.path_probs[0].max() <= 1
    probe = Probe(variant="geometric")  # follows the instruction by construction
    real = LabelCache(ctx.session, lambda f: None).compute_now(5)
    base = compute_frame(ctx, 5, probe, pr, real)
    assert base.frame == 5 and base.image.shape == (64, 96, 3) and base.sources == ("route",)
    assert base.path_probs[0].shape == (64, 96)
    gps_err = np.linalg.norm(ctx.gps_xy_m[5] - ctx.pose_xyzyaw[5, :2])
    assert base.metrics["gps_error_m"] == gps_err
    assert np.isfinite(base.metrics["iou"]) == (real is not None)
    left = compute_frame(ctx, 5, Probe(source="left", variant=probe.variant), pr, real)
    right = compute_frame(ctx, 5, Probe(source="right", variant=probe.variant), pr, real)
    assert np.abs(left.path_probs[0] - right.path_probs[0]).mean() > 0.01
    assert not np.array_equal(left.instructions[0], right.instructions[0])
    shifted = compute_frame(ctx, 5, Probe(lateral_m=3.0, variant=probe.variant), pr, real)
    moved = np.linalg.norm(shifted.instruction_center_xy_m - base.instruction_center_xy_m)
    assert abs(moved - 3.0) < 1e-6  # the crop centre moves by the GPS offset
    both = compute_frame(ctx, 5, Probe(compare=True, variant=probe.variant), pr, real)
    assert both.sources == ("route", "straight", "left", "right") and len(both.instructions) == 4
    # the human's future trajectory starts at the vehicle and runs forward (drive goes +x)
    fut = base.future_vehicle_xy_m
    assert np.allclose(fut[0], 0.0, atol=1e-6) and fut[-1, 0] > 5.0
