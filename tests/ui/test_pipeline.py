"""One frame through the core as the page computes it (real stages, a tiny drive)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from factories import write_tiny_session

from navviz.evaluate.metrics import iou
from navviz.frame import Predictors
from navviz.session import Session
from navviz.ui.labelcache import LabelCache
from navviz.ui.pipeline import DriveContext, Probe, compute_frame


def test_frame_result_follows_the_probe(tmp_path: Path) -> None:
    pr = Predictors()
    ctx = DriveContext.open(Session.open(write_tiny_session(tmp_path / "d", frames=30, h=64, w=96)), pr)
    assert "geometric" in pr.names()
    model = compute_frame(ctx, 5, Probe(variant=pr.default()))  # the default (shipped model when present)
    assert model.path_probs[0].shape == (64, 96) and 0 <= model.path_probs[0].min() <= model.path_probs[0].max() <= 1
    probe = Probe(variant="geometric")  # the drawn route placed with the erroneous pose
    real = LabelCache(ctx.session, lambda f: None).compute_now(5)
    assert real is not None
    base = compute_frame(ctx, 5, probe, real)
    assert base.frame == 5 and base.image.shape == (64, 96, 3) and base.sources == ("route",)
    assert base.path_probs[0].shape == (64, 96)
    gps_err = np.linalg.norm(ctx.gps_xy_m[5] - ctx.pose_xyzyaw[5, :2])
    assert base.metrics["gps_error_m"] == gps_err
    assert np.isfinite(base.metrics["iou"])
    left = compute_frame(ctx, 5, Probe(source="left", variant=probe.variant), real)
    right = compute_frame(ctx, 5, Probe(source="right", variant=probe.variant), real)
    assert not np.array_equal(left.instructions[0], right.instructions[0])
    # the geometric baseline follows its route, not the instruction; it moves with the GPS error
    assert np.array_equal(left.path_probs[0], right.path_probs[0])
    shifted = compute_frame(ctx, 5, Probe(lateral_m=3.0, variant=probe.variant), real)
    moved = np.linalg.norm(shifted.instruction_center_xy_m - base.instruction_center_xy_m)
    assert abs(moved - 3.0) < 1e-6  # the crop centre moves by the GPS offset
    assert not np.array_equal(shifted.path_probs[0], base.path_probs[0])
    assert shifted.metrics["iou"] < base.metrics["iou"]
    both = compute_frame(ctx, 5, Probe(compare=True, variant=pr.default()), real)
    assert both.sources == ("route", "straight", "left", "right") and len(both.instructions) == 4
    from navviz.model.path import path_mask  # each path's region, made once, is that of its probability

    assert len(both.path_masks) == 4
    assert all(np.array_equal(m, path_mask(p)) for m, p in zip(both.path_masks, both.path_probs, strict=True))
    assert base.metrics["iou"] == iou(base.path_masks[0], real.path_mask)
    # the human's future trajectory starts at the vehicle and runs forward (drive goes +x)
    fut = base.future_vehicle_xy_m
    assert np.allclose(fut[0], 0.0, atol=1e-6) and fut[-1, 0] > 5.0


def test_cached_parts_and_a_late_label_give_the_same_result(tmp_path: Path) -> None:
    """What the stages keep between redraws (the frame's inputs, the paths, the cost map
    before the weak label arrived) gives what a fresh compute on new stages gives."""
    session = Session.open(write_tiny_session(tmp_path / "d", frames=30, h=64, w=96))
    ctx = DriveContext.open(session)
    probe = Probe(source="left", variant="geometric")
    real = LabelCache(ctx.session, lambda f: None).compute_now(5)
    assert real is not None
    compute_frame(ctx, 6, probe)  # another frame in the cache
    unlabelled = compute_frame(ctx, 5, probe)  # before the label
    late = compute_frame(ctx, 5, probe, real)  # the label arrives: only the metrics are new
    fresh = compute_frame(DriveContext.open(session), 5, probe, real)
    assert np.isnan(unlabelled.metrics["iou"]) and np.isfinite(late.metrics["iou"])
    assert late.cpu_ms["read"] < 5.0 and late.cpu_ms["predict"] < 5.0  # nothing read or predicted again
    assert late.frame == 5 and late.sources == fresh.sources
    assert np.array_equal(late.image, fresh.image) and np.array_equal(late.path_probs[0], fresh.path_probs[0])
    assert np.array_equal(late.scan.points_vehicle_m, fresh.scan.points_vehicle_m)
    assert np.array_equal(late.real_mask, fresh.real_mask)
    assert late.metrics.keys() == fresh.metrics.keys()
    assert all(np.isclose(late.metrics[k], fresh.metrics[k], equal_nan=True) for k in fresh.metrics)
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
