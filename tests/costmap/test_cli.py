"""``navviz costmap --real-path`` and ``navviz label`` end to end on the tiny drive."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from navviz.cli import main
from navviz.costmap import GridConfig


def test_costmap_command_writes_every_format(tiny_session: Path, tmp_path: Path, capsys) -> None:
    X, Y = GridConfig().shape
    for name in ("cm.png", "cm.npy", "ros/cm.pgm", "cm.ply"):
        assert main(["costmap", str(tiny_session), "--frame", "3", "--real-path", "--out", str(tmp_path / name)]) == 0
    out = capsys.readouterr().out
    assert "NLL" in out and "planned" in out
    png = cv2.imread(str(tmp_path / "cm.png"))
    assert png.shape == (3 * X, 3 * Y, 3)
    layers = np.load(tmp_path / "cm.npy")
    assert layers.shape == (5, X, Y) and layers.dtype == np.float32
    assert (tmp_path / "ros/cm.yaml").read_text().startswith("image: cm.pgm")
    assert (tmp_path / "cm.ply").stat().st_size > 1000


def test_costmap_drive_summary(tiny_session: Path, capsys) -> None:
    assert main(["costmap", str(tiny_session), "--drive", "--every", "5", "--real-path", "--json"]) == 0
    import json

    summary = json.loads(capsys.readouterr().out)
    assert summary["frames"] == 4 and 0.0 < summary["prob_5m"] <= 1.0


def test_costmap_command_rejects_bad_input(tiny_session: Path, tmp_path: Path, capsys) -> None:
    assert main(["costmap", str(tiny_session), "--frame", "99", "--real-path", "--out", str(tmp_path / "a.png")]) == 1
    assert main(["costmap", str(tiny_session), "--frame", "1", "--real-path", "--out", str(tmp_path / "a.bmp")]) == 1
    assert main(["costmap", str(tiny_session), "--frame", "1", "--offset", "x", "--out", str(tmp_path / "a.png")]) == 1
    err = capsys.readouterr().err
    assert "outside 0..19" in err and "unknown output kind" in err and "--offset" in err


def test_label_command(tiny_session: Path, tmp_path: Path, capsys) -> None:
    assert main(["label", str(tiny_session), "--frame", "0", "--out", str(tmp_path / "l.png")]) == 0
    assert cv2.imread(str(tmp_path / "l.png")).shape == (64, 96, 3)
    assert "path" in capsys.readouterr().out
    assert main(["label", str(tiny_session), "--check", "--every", "5"]) == 0
    assert "drivable (simulator truth)" in capsys.readouterr().out
    assert main(["label", str(tiny_session)]) == 1


@pytest.mark.parametrize("text", ["1,2", "1,-2,5"])
def test_offset_parsing(text: str) -> None:
    from navviz.commands.costmap_cmds import parse_offset

    off = parse_offset(text)
    assert off.lateral_m == 1.0 and abs(off.longitudinal_m) == 2.0
