"""The shipped default follows instructions: a short fixed drive with junction probes.

The drive is the demo route of world 0 (the legacy grid the shipped weights know) with drive
seed 7, at half the camera resolution, capped at 300 frames: two junctions (a T-junction
with left / straight, twice), so four probes. At each the fake instruction of every way is
drawn and the turn the predicted path takes is read (``navviz.evaluate.turn_direction``).
The shipped default must follow all of them, and ``blank_instruction`` (the same model with
an empty instruction) must miss at least one: otherwise the probes would not measure the
instruction at all. Measured when written: rand_navi 4 of 4, blank_instruction 2 of 4.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from navviz.evaluate.run import compliance_rows
from navviz.frame import FrameStages, Predictors
from navviz.model import DEFAULT_VARIANT, Predictor, shipped_weights
from navviz.model.baselines import BlankInstruction
from navviz.session import Session
from navviz.sim import SimConfig, simulate


@pytest.fixture(scope="module")
def probe_drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    cfg = SimConfig(route="demo", world_seed=0, drive_seed=7, frames=300, image_hw=(157, 324),
                    laser_azimuth_steps=180, cars=2, cyclists=0, pedestrians=4, crossers=0, truth_classes=False)
    return simulate(cfg, tmp_path_factory.mktemp("behaviour") / "probe_drive")


def test_the_shipped_default_follows_the_probes_and_a_blank_instruction_does_not(probe_drive: Path) -> None:
    session = Session.open(probe_drive)
    default = Predictor.load(shipped_weights(DEFAULT_VARIANT))
    stages = FrameStages.open(session, Predictors({"default": default, "blank": BlankInstruction(default)}))
    rows = compliance_rows(stages, ["default", "blank"])
    probes = [r for r in rows if r["model"] == "default"]
    assert len({r["frame"] for r in probes}) == 2 and len(probes) == 4
    assert {r["told"] for r in probes} == {"left", "straight"}
    missed = [f"{r['frame']}: {r['told']} -> {r['went']}" for r in probes if not r["ok"]]
    assert not missed, f"the shipped {DEFAULT_VARIANT} did not follow: {missed}"
    assert any(not r["ok"] for r in rows if r["model"] == "blank")
