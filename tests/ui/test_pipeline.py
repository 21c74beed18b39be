"""One frame through the core as the page computes it (real stages, a tiny drive)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from factories import write_tiny_session

from navviz.evaluate.metrics import iou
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
    from navviz.model.path import path_mask  # each path's region, made once, is that of its probability

    assert len(both.path_masks) == 4 and not np.array_equal(both.path_masks[2], both.path_masks[3])
    assert all(np.array_equal(m, path_mask(p)) for m, p in zip(both.path_masks, both.path_probs, strict=True))
    assert real is not None and base.metrics["iou"] == iou(base.path_masks[0], real)
    # the human's future trajectory starts at the vehicle and runs forward (drive goes +x)
    fut = base.future_vehicle_xy_m
    assert np.allclose(fut[0], 0.0, atol=1e-6) and fut[-1, 0] > 5.0


def test_kept_inputs_and_a_late_label_give_the_same_result(tmp_path: Path) -> None:
    """What the page keeps between redraws (the frame's inputs, the result before its weak
    label arrived) gives what a fresh compute gives."""
    from navviz.ui.pipeline import frame_inputs, with_real_mask

    ctx = DriveContext.open(Session.open(write_tiny_session(tmp_path / "d", frames=30, h=64, w=96)))
    pr = Predictors()
    probe = Probe(source="left", variant="geometric")
    real = LabelCache(ctx.session, lambda f: None).compute_now(7)
    assert real is not None
    fresh = compute_frame(ctx, 7, probe, pr, real)
    kept = compute_frame(ctx, 7, probe, pr, real, frame_inputs(ctx, 7))
    late = with_real_mask(ctx, compute_frame(ctx, 7, probe, pr, None, frame_inputs(ctx, 7)), real)
    for res in (kept, late):
        assert res.frame == 7 and res.sources == fresh.sources
        assert np.array_equal(res.image, fresh.image) and np.array_equal(res.path_probs[0], fresh.path_probs[0])
        assert np.array_equal(res.scan.points_vehicle_m, fresh.scan.points_vehicle_m)
        assert np.array_equal(res.real_mask, fresh.real_mask)
        assert res.metrics.keys() == fresh.metrics.keys()
        assert all(np.isclose(res.metrics[k], fresh.metrics[k], equal_nan=True) for k in fresh.metrics)
    other = frame_inputs(ctx, 8)  # inputs of another frame are not used for this one
    assert np.array_equal(compute_frame(ctx, 7, probe, pr, real, other).image, fresh.image)
    assert set(fresh.cpu_ms) == {"read", "instruction", "predict", "costmap", "metrics"}


def test_shown_resends_only_changed_views() -> None:
    from navviz.ui.panels.common import Shown

    shown = Shown()
    assert shown.changed("camera", (1, 5, Probe()))
    assert not shown.changed("camera", (1, 5, Probe()))
    assert shown.changed("camera", (1, 5, Probe(source="left")))
    assert shown.changed("map", (1, 5))
    shown.forget("camera")
    assert shown.changed("camera", (1, 5, Probe(source="left"))) and not shown.changed("map", (1, 5))
    shown.forget()
    assert shown.changed("map", (1, 5))
