"""The README's figure blocks come from the reports: they agree now, and a report that
changes (a new model, a new field, a renamed one) is either rendered or refused by name."""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from tools import readme_figures as rf

ROOT = Path(__file__).resolve().parents[2]


def test_readme_blocks_agree_with_reports() -> None:
    text = (ROOT / "README.md").read_text()
    assert rf.BLOCK.search(text), "README.md has no figures blocks"
    new, changed = rf.fill(text, ROOT)
    assert changed == [], f"README.md disagrees with {changed}: run `make readme`"
    assert new == text


def test_every_report_number_in_the_headline_is_the_reports(tmp_path: Path) -> None:
    """An independent reading of the JSON: each model's IOU and compliance, rounded as shown."""
    rep = json.loads((ROOT / "reports/test_0.json").read_text())
    block = rf.render_headline(rep, "reports/test_0.json")
    for m, row in rep["table_I"].items():
        line = next(ln for ln in block.splitlines() if ln.startswith(f"| `{m}` |"))
        assert f"{row['iou_pct']:.1f}" in line.split("|")[2]
        if m in rep.get("compliance", {}):
            assert line.split("|")[-2].strip().startswith(f"{rep['compliance'][m]['pct']:.1f} (")


def test_every_number_in_the_honest_block_is_the_reports() -> None:
    """The README's honest table (procedural test worlds): precise and GPS-only IOU, nll_norm
    and compliance of each model, read independently from the JSON."""
    rep = json.loads((ROOT / "reports/proc_test_ahead.json").read_text())
    block = rf.render_honest(rep, "reports/proc_test_ahead.json")
    assert f"chance {rep['chance_nll_norm']['5m']:.2f}." in block
    for m in rep["models"]:
        cells = [c.strip() for c in next(ln for ln in block.splitlines() if ln.startswith(f"| `{m}` |")).split("|")]
        assert cells[2] == f"{rep['table_I'][m]['iou_pct']:.1f}" and cells[3] == f"{rep['gps_only'][m]['iou_pct']:.1f}"
        assert cells[5] == f"{rep['table_III_norm'][m]['precise']['nll_norm_5m']:.2f}"
        if m in rep["compliance"]:
            assert cells[6].startswith(f"{rep['compliance'][m]['pct']:.1f} ({rep['compliance'][m]['probes']};")


def _repo_with_report(tmp_path: Path, rep: dict) -> Path:
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports/r.json").write_text(json.dumps(rep))
    return tmp_path


def _block(kind: str = "headline", src: str = "reports/r.json") -> str:
    return f"# x\n\n<!-- figures:{kind} {src} -->\nstale\n<!-- /figures -->\n\ntail\n"


def _report(models: dict[str, float]) -> dict:
    return {"frames": 7, "models": list(models), "config": {"stride": 5},
            "table_I": {m: {"iou_pct": v, "cover_rate_pct": 90.0, "dyaw_deg": math.nan, "paper": None}
                        for m, v in models.items()},
            "table_III": {m: {"nll_5m": 0.5, "paper": None} for m in models},
            "iou_vs_gps_error": {m: {"0": v, "4": v - 1, "12": v - 2} for m, v in models.items()},
            "compliance": {m: {"pct": 50.0, "probes": 4, "interval_95_pct": [15.0, 85.0]} for m in models}}


def test_added_model_and_field_render(tmp_path: Path) -> None:
    rep = _report({"a": 80.0, "new_baseline": 12.0})
    rep["table_I"]["a"]["some_new_field"] = 3  # a field the README does not show
    rep["brand_new_table"] = {"a": 1}
    root = _repo_with_report(tmp_path, rep)
    new, changed = rf.fill(_block(), root)
    assert changed == ["headline reports/r.json"]
    assert "| `new_baseline` | 12.0 |" in new
    assert "at 12 m GPS error" in new  # the largest error of the curve, by value not by string
    assert "| - |" in new  # NaN dyaw shows as a dash
    assert new.endswith("<!-- /figures -->\n\ntail\n")
    again, changed2 = rf.fill(new, root)
    assert (again, changed2) == (new, [])


def test_model_missing_from_one_table_shows_dash(tmp_path: Path) -> None:
    rep = _report({"a": 80.0, "b": 70.0})
    del rep["compliance"]["b"]
    new, _ = rf.fill(_block(), _repo_with_report(tmp_path, rep))
    row_b = next(ln for ln in new.splitlines() if ln.startswith("| `b` |"))
    assert row_b.endswith("| - |")


def test_renamed_field_is_refused_by_name(tmp_path: Path) -> None:
    rep = _report({"a": 80.0})
    rep["table_I"]["a"]["iou"] = rep["table_I"]["a"].pop("iou_pct")
    with pytest.raises(rf.FiguresError, match=r"r\.json.*IOU"):
        rf.fill(_block(), _repo_with_report(tmp_path, rep))


@pytest.mark.parametrize("content, match", [(None, "not found"), ("{nope", "not valid JSON"), ("[1]", "JSON object")])
def test_bad_report_files(tmp_path: Path, content: str | None, match: str) -> None:
    (tmp_path / "reports").mkdir()
    if content is not None:
        (tmp_path / "reports/r.json").write_text(content)
    with pytest.raises(rf.FiguresError, match=match):
        rf.fill(_block(), tmp_path)


def test_check_fails_then_write_fixes(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                      capsys: pytest.CaptureFixture[str]) -> None:
    root = _repo_with_report(tmp_path, _report({"a": 80.0}))
    shutil.copy(ROOT / "reports/benchmarks.json", root / "reports/benchmarks.json")
    md = root / "README.md"
    md.write_text(_block() + _block("bench", "reports/benchmarks.json"))
    monkeypatch.setattr(rf, "ROOT", root)
    assert rf.main(["--check", str(md)]) == 1
    assert "disagrees" in capsys.readouterr().err
    assert rf.main(["--write", str(md)]) == 0
    assert rf.main(["--check", str(md)]) == 0
    assert "| `a` | 80.0 |" in md.read_text()
    assert "bench_dtw.py" in md.read_text()


def test_unknown_block_kind(tmp_path: Path) -> None:
    with pytest.raises(rf.FiguresError, match="unknown figures block"):
        rf.fill(_block(kind="nosuch"), _repo_with_report(tmp_path, _report({"a": 1.0})))
