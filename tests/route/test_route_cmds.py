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


def test_align_keeps_saved_pins_unless_told_and_says_how_many_it_drops(tiny_session: Path, capsys) -> None:  # noqa: ANN001
    """Issue 21, 6: re-aligning without --keep-pins silently dropped the pins saved from the page."""
    assert main(["align", str(tiny_session), "--pin", "5:3", "--pin", "12:8"]) == 0  # as the page saves them
    capsys.readouterr()
    assert main(["align", str(tiny_session), "--spacing", "2.0"]) == 0
    assert "kept 2 saved pins" in capsys.readouterr().out
    saved = read_alignment(tiny_session)[0]
    assert {(p.frame, p.route_index) for p in saved.pins} == {(5, 3), (12, 8)}
    assert main(["align", str(tiny_session), "--pin", "12:9", "--json"]) == 0  # a given pin wins on its frame
    assert {(p["frame"], p["route_index"]) for p in json.loads(capsys.readouterr().out)["pins"]} == {(5, 3), (12, 9)}
    assert main(["align", str(tiny_session), "--drop-pins"]) == 0
    assert "dropped 2 saved pins" in capsys.readouterr().out
    assert read_alignment(tiny_session)[0].pins == ()
    assert main(["align", str(tiny_session), "--drop-pins", "--keep-pins"]) == 1


def test_instruction_writes_a_png_and_explains_levels(tiny_session: Path, tmp_path: Path, capsys) -> None:  # noqa: ANN001
    out = tmp_path / "inst.png"
    assert main(["instruction", str(tiny_session), "--frame", "3", "--level", "hard", "--fake", "left",
                 "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "hard 12-18 % = 2.64-3.96 m" in text
    img = cv2.imread(str(out))
    assert img.shape == (256, 256, 3)
    assert main(["instruction", str(tiny_session), "--frame", "3", "--offset", "1,x,0", "--out", str(out)]) == 1
