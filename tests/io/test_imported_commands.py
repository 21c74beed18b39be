"""Every command runs on an imported session (a simulated drive that went through an MCAP bag):
info, validate, align, instruction, label, costmap, evaluate, export-rrd, train (a few steps)."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import pytest
from bagfactory import BagSpec, write_bag

from navviz.cli import main
from navviz.session import Session


@pytest.fixture(scope="module")
def imported(sim_drive: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    tmp = tmp_path_factory.mktemp("imp")
    bag = write_bag(sim_drive, tmp / "bag", BagSpec(fmt="mcap"))
    lat, lon = Session.open(sim_drive).manifest.georef.origin_lat_lon
    assert main(["import", "rosbag", str(bag), "--out", str(tmp / "drive"), "--origin", f"{lat},{lon}"]) == 0
    return tmp / "drive"


def test_info_validate_align(imported, capsys):
    assert main(["info", str(imported), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["provenance"]["kind"] == "import" and info["frames"] == 40
    assert info["provenance"]["params"]["route"]["placeholder"] == "driven trajectory"
    assert main(["validate", str(imported), "--decode-every", "5"]) == 0
    assert main(["align", str(imported)]) == 0
    assert "40 frames aligned" in capsys.readouterr().out


def test_instruction_label_costmap(imported, tmp_path, capsys):
    for argv in (["instruction", str(imported), "--frame", "10", "--out", str(tmp_path / "i.png")],
                 ["label", str(imported), "--frame", "10", "--out", str(tmp_path / "l.png")],
                 ["costmap", str(imported), "--frame", "10", "--out", str(tmp_path / "c.png")]):
        assert main(argv) == 0, capsys.readouterr().err
        png = cv2.imread(argv[-1])
        assert png is not None and png.std() > 0  # a real picture, not a blank


def test_evaluate_and_export(imported, tmp_path, capsys):
    assert main(["evaluate", "--sessions", str(imported), "--models", "basic", "--stride", "10", "--json"]) == 0
    out = capsys.readouterr().out
    assert "basic" in out
    rrd = tmp_path / "d.rrd"
    assert main(["export-rrd", str(imported), "--out", str(rrd), "--frames", "0:4"]) == 0
    assert rrd.stat().st_size > 10_000


def test_train_a_few_steps(imported, tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["train", "--sessions", str(imported), "--out", str(out), "--input-hw", "32", "64", "--depth", "5",
                 "--ngf", "4", "--ndf", "4", "--n-layers", "2", "--epochs", "1", "--epochs-decay", "0",
                 "--batch-size", "4", "--max-steps", "3", "--cache-dir", str(tmp_path / "c"), "--quiet"]) == 0
    assert json.loads(capsys.readouterr().out.strip().splitlines()[-1])["steps"] == 3
    assert (out / "generator.safetensors").is_file()
