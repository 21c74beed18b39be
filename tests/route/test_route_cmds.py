"""``navviz align`` and ``navviz instruction`` end to end on a tiny session."""

from __future__ import annotations

import json
from pathlib import Path

import cv2

from navviz.cli import main
from navviz.route import read_alignment


def test_align_saves_pins_and_prints_quality(tiny_session: Path, capsys) -> None:  # noqa: ANN001
    assert main(["align", str(tiny_session), "--pin", "5:3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["revision"] == 1 and out["pins"] == [{"frame": 5, "route_index": 3, "kind": "pin"}]
    assert out["quality"]["frames"] == 20 and out["quality"]["heading_flipped_pct"] == 0.0
    assert read_alignment(tiny_session)[0].route_index[5] == 3
    assert main(["align", str(tiny_session)]) == 0
    assert "revision 2" in capsys.readouterr().out
    assert main(["align", str(tiny_session), "--pin", "5:900"]) == 1
    assert "outside" in capsys.readouterr().err


def test_instruction_writes_a_png_and_explains_levels(tiny_session: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "inst.png"
    assert main(["instruction", str(tiny_session), "--frame", "3", "--level", "hard", "--fake", "left",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "hard 12-18 % = 2.64-3.96 m" in text
    img = cv2.imread(str(out))
    assert img.shape == (256, 256, 3)
    assert main(["instruction", str(tiny_session), "--frame", "3", "--offset", "1,x,0", "--out", str(out)]) == 1
