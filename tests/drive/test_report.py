"""The benchmark report from hand-made run rows: the aggregate, the table, the plot file."""

from __future__ import annotations

import json

import cv2
import pytest

from navviz.drive import DriveConfig
from navviz.drive.report import aggregate, write_report
from navviz.drive.score import DriveScore


def row(model: str, bias: float, completion: float, completed: bool, interventions: int, km: float,
        ped: int = 0, status: str = "completed") -> dict:
    s = DriveScore(completion, completed, interventions, 0, ped, 0, 1.0, 2.0, 5.0, km, interventions,
                   interventions / km, 30.0)
    return {"config": DriveConfig(model=model, gps_bias_m=bias).to_dict(), "status": status, "partial": False,
            "score": s.to_dict(), "events": [], "wall_s": 60.0}


def test_aggregate_per_model_and_bias() -> None:
    rows = [row("rand_navi", 5.0, 100.0, True, 0, 0.2), row("rand_navi", 5.0, 60.0, False, 2, 0.3, ped=1),
            row("geometric", 5.0, 40.0, False, 3, 0.1)]
    rows.append({**row("rand_navi", 5.0, 0, False, 0, 1.0), "score": None, "status": "error: boom"})
    agg = aggregate(rows)
    a = agg[("rand_navi", 5.0)]
    assert a["runs"] == 3 and a["failed"] == 1
    assert a["completed_pct"] == pytest.approx(50.0) and a["completion_pct"] == pytest.approx(80.0)
    assert a["collisions"] == (0, 1, 0)
    assert a["interventions_per_km"] == pytest.approx(2 / 0.5)  # over all the km driven, not a mean of rates
    assert agg[("geometric", 5.0)]["completion_pct"] == pytest.approx(40.0)


def test_write_report_files(tmp_path) -> None:
    rows = [row("rand_navi", b, 100.0 - 5 * b, b == 0, int(b), 0.2) for b in (0.0, 2.5, 5.0)]
    rows.append(row("oracle", 0.0, 100.0, True, 0, 0.2))
    out = tmp_path / "closed_loop.md"
    write_report(rows, out, "navviz drive-bench ...", 120.0, ["a note"], jobs=2)
    md = out.read_text()
    assert "| rand_navi | 5 | 1 | 0 | 75.0 |" in md and "a note" in md
    assert "sum to 4.0 min (2.0 min on 2 parallel jobs)" in md
    img = cv2.imread(str(tmp_path / "closed_loop.png"))
    assert img is not None and img.shape[0] > 200
    assert len(json.loads((tmp_path / "closed_loop.json").read_text())) == 4
