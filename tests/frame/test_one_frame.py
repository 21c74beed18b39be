"""One frame, one probe: the web tool, the Rerun export and the evaluation report the same
metrics, because all three run ``navviz.frame.run_frame`` (real stages, a tiny drive, a
tiny model written as a real checkpoint, the .rrd read back with rerun's reader)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from factories import write_tiny_session

from navviz.evaluate.run import EvalConfig, evaluate_sessions
from navviz.frame import GEOMETRIC, METRICS, FrameStages, Probe, run_frame
from navviz.log import streams as S
from navviz.log.export import export_session
from navviz.log.readback import component_values
from navviz.log.stages import ExportConfig
from navviz.model import GeneratorConfig, Predictor, build_generator, save_checkpoint
from navviz.session import Session
from navviz.ui.labelcache import LabelCache
from navviz.ui.pipeline import DriveContext, compute_frame
from navviz.ui.pipeline import Probe as PageProbe


@pytest.fixture(scope="module")
def drive(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("one_frame")
    torch.manual_seed(0)
    ckpt = save_checkpoint(root / "tiny.safetensors", build_generator(GeneratorConfig((32, 64), ngf=4, depth=5)))
    return write_tiny_session(root / "drive", frames=30, h=64, w=96), ckpt


def _rrd_metrics(path: Path, frame: int) -> dict[str, float]:
    out = {}
    for name in METRICS:
        vals = [v for f, v in component_values(path, f"{S.METRICS}/{name}", "Scalars:scalars") if f == frame]
        if vals:
            out[name] = float(vals[0][0])
    return out


@pytest.mark.parametrize("variant", ["model", GEOMETRIC])
def test_web_tool_rerun_and_evaluation_agree(drive: tuple[Path, Path], tmp_path: Path, variant: str) -> None:
    folder, ckpt = drive
    session = Session.open(folder)
    frame = 12
    name = str(ckpt) if variant == "model" else GEOMETRIC
    # the evaluation's "precise" condition: the instruction at the precise pose, no offset
    models = {str(ckpt): Predictor.load(ckpt)} if variant == "model" else {}
    rec = evaluate_sessions([folder], models, EvalConfig(stride=frame, max_frames=2, compliance=False))
    (row,) = [r for r in rec.rows if r["frame"] == frame and r["model"] == name and r["condition"] == "precise"]
    # the web tool, with the instruction centred on the precise pose
    ctx = DriveContext.open(session)
    labels = LabelCache(session, lambda f: None)
    label = labels.compute_now(frame)
    labels.stop()  # its worker thread ends (left running, it outlived the test)
    page = compute_frame(ctx, frame, PageProbe(variant=name, centre="pose"), label).metrics
    # the export, read back from the .rrd
    out = tmp_path / "one.rrd"
    export_session(folder, out, ExportConfig(variant=name, source="pose", frames=(frame, frame + 1)))
    logged = _rrd_metrics(out, frame)

    assert math.isfinite(row["iou"]) and math.isfinite(row["nll_5m"])  # the frame has a label and a future
    for k in METRICS:
        assert page[k] == row[k] or (math.isnan(page[k]) and math.isnan(row[k])), k
        if math.isfinite(row[k]):
            assert logged[k] == row[k], k  # rerun stores float64: the very number
        else:
            assert k not in logged, k  # NaN is not logged
    # and it is what run_frame computes for that probe
    st = FrameStages.open(session)
    direct = run_frame(st, frame, Probe(name, centre="pose"), st.label(frame)).metrics
    assert all(direct[k] == row[k] or (np.isnan(direct[k]) and np.isnan(row[k])) for k in METRICS)


def test_geometric_is_the_route_placed_with_the_erroneous_pose(drive: tuple[Path, Path]) -> None:
    """One meaning: the instruction's (erroneous) centre and the heading error place the
    drawn route; a fake instruction does not change it; a lateral error moves it."""
    from navviz.labels import geometric_path_mask
    from navviz.route import Offset

    session = Session.open(drive[0])
    st = FrameStages.open(session)
    probe = Probe(GEOMETRIC, offset=Offset(1.5, 0.0, 0.1), centre="gps")
    p = run_frame(st, 12, probe)
    centre = np.asarray(p.instruction.center_xy_m, float)
    yaw = float(session.pose_at_frames(np.array([12]))[0, 3]) + 0.1
    want = geometric_path_mask(st.route_points.xy_m, np.array([centre[0], centre[1], yaw]),
                               session.manifest.calibration, near_s_m=float(st.alignment.s_m[12]))
    assert np.array_equal(p.path_prob > 0.5, want) and want.any()
    left = run_frame(st, 12, Probe(GEOMETRIC, fake="left", offset=probe.offset))
    assert np.array_equal(left.path_prob, p.path_prob)
    precise = run_frame(st, 12, Probe(GEOMETRIC))
    assert not np.array_equal(precise.path_prob, p.path_prob)
