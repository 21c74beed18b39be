"""Evaluation logging: metrics over frames, the worst frames, compliance probes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from navviz.log import streams as S
from navviz.log.evaluation import (
    WORST_DOC,
    WORST_LOG,
    log_evaluation,
    log_evaluation_file,
    metrics_from_rows,
    worst_frames,
)
from navviz.log.readback import component_values, read_rrd
from navviz.log.recording import close_recording, new_recording
from navviz.session import Session


def test_log_evaluation_series_and_worst_frames(tmp_path: Path, tiny_session: Path) -> None:
    s = Session.open(tiny_session)
    frames = np.arange(0, 20, 4)
    iou = np.array([0.9, 0.2, np.nan, 0.5, 0.1])
    worst = worst_frames(frames, iou, n=2)
    assert worst == [16, 4]
    out = tmp_path / "eval.rrd"
    rec = new_recording("eval", rrd_path=out)
    log_evaluation(rec, {"iou": iou, "cover_rate": 1.0 - iou}, frames, worst, session=s)
    close_recording(rec)
    summary = read_rrd(out)
    got = component_values(out, "evaluation/iou", "Scalars:scalars")
    assert [(f, v[0]) for f, v in got] == [(0, 0.9), (4, 0.2), (12, 0.5), (16, 0.1)]  # NaN at frame 8 left out
    assert summary.rows["evaluation/iou"]["time"] == 4
    assert [f for f, _ in component_values(out, S.CAMERA_IMAGE, "EncodedImage:blob")] == [4, 16]
    assert [v[0] for _, v in component_values(out, WORST_LOG, "TextLog:text")] == [
        "worst #2: frame 4", "worst #1: frame 16"]  # sorted by frame on read-back
    (_, doc), = component_values(out, WORST_DOC, "TextDocument:text")
    assert "| 16 | 0.100 | 0.900 |" in doc[0]
    assert S.TRAJECTORY in summary.entities  # the drive's context came with it


def test_log_evaluation_file_from_records(tmp_path: Path) -> None:
    rows = [
        {"model": m, "condition": c, "group": "x", "frame": f, "iou": iou, "cover_rate": 0.5, "dyaw_deg": 2.0,
         "nll_5m": 1.0, "nll_10m": float("nan")}
        for m, bias in (("basic", 0.0), ("rand_per", 0.1))
        for c in ("precise", "minor")
        for f, iou in ((0, 0.8 + bias), (10, 0.3 + bias), (20, 0.6 + bias))
    ]
    compliance = [{"model": "basic", "frame": 10, "told": "left", "went": "straight", "ok": False}]
    frames, series = metrics_from_rows(rows, ("iou", "nll_10m"))
    assert frames.tolist() == [0, 10, 20] and np.isnan(series["basic/minor/nll_10m"]).all()
    summary = log_evaluation_file(tmp_path / "e.rrd", rows, compliance, n_worst=2)
    got = component_values(tmp_path / "e.rrd", "evaluation/rand_per/precise/iou", "Scalars:scalars")
    np.testing.assert_allclose([v[0] for _, v in got], [0.9, 0.4, 0.7])
    assert "evaluation/basic/precise/nll_10m" not in summary.entities  # all NaN: nothing to plot
    worst = [v[0] for _, v in component_values(tmp_path / "e.rrd", WORST_LOG, "TextLog:text")]
    assert worst == ["worst #1: frame 10", "worst #2: frame 20"]
    (_, line), = component_values(tmp_path / "e.rrd", "evaluation/compliance", "TextLog:text")
    assert line[0] == "compliance model=basic ok=False told=left went=straight"
    assert summary.blueprints == 1
