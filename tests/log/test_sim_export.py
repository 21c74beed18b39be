"""A tiny simulated drive exported through the stages, checked by rerun's verifier and reader."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
from factories import require_tool

from navviz.log import streams as S
from navviz.log.export import export_session
from navviz.log.live import rerun_binary
from navviz.log.readback import component_values, read_rrd
from navviz.log.stages import ExportConfig
from navviz.session import Session
from navviz.sim.config import SimConfig
from navviz.sim.simulate import simulate


@pytest.fixture(scope="module")
def sim_drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cfg = SimConfig(frames=12, image_hw=(64, 128), laser_azimuth_steps=180, pedestrians=2, cars=1, cyclists=0)
    return simulate(cfg, tmp_path_factory.mktemp("sim") / "drive")


def test_simulated_drive_export(tmp_path: Path, sim_drive: Path) -> None:
    out = tmp_path / "sim.rrd"
    res = export_session(sim_drive, out, ExportConfig(variant="geometric", fake="left", frames=(0, 12)))
    assert res.frames == 12 and not res.missing
    proc = subprocess.run([require_tool(str(rerun_binary())), "rrd", "verify", str(out)], capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    summary = read_rrd(out)
    for ent in (S.CAMERA_IMAGE, S.LASER, S.VEHICLE, S.INSTRUCTION, S.PATH_PROB, S.COST_MESH, S.PLANNED_PATH):
        assert summary.rows[ent]["frame"] == 12, ent
    s = Session.open(sim_drive)
    want = s.pose_at_frames(np.array([11]))[0]
    (_, t), = [tv for tv in component_values(out, S.VEHICLE, "Transform3D:translation") if tv[0] == 11]
    np.testing.assert_allclose(t[0], want[:3], atol=1e-4)
    (_, fake), = [tv for tv in component_values(out, S.INSTRUCTION, "fake") if tv[0] == 0][:1]
    assert fake == ["left"]
