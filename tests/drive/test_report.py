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
    lo, hi = a["completed_ci_pct"]  # 1 of 2: the Wilson interval is wide, and holds the rate
    assert 0.0 < lo < 50.0 < hi < 100.0 and hi - lo > 70.0
    assert a["collisions"] == (0, 1, 0)
    assert a["interventions_per_km"] == pytest.approx(2 / 0.5)  # over all the km driven, not a mean of rates
    assert agg[("geometric", 5.0)]["completion_pct"] == pytest.approx(40.0)


def test_runs_of_another_stop_cost_are_rows_of_their_own() -> None:
    """A resumed report keeps runs recorded before the planner's stop cost existed (5) apart
    from the default's, and names them."""
    old = row("rand_navi", 5.0, 50.0, False, 1, 0.2)
    del old["config"]["stop_cost_per_m"]
    agg = aggregate([row("rand_navi", 5.0, 100.0, True, 0, 0.2), old])
    assert agg[("rand_navi", 5.0)]["runs"] == 1 and agg[("rand_navi", 5.0)]["completed_pct"] == 100.0
    assert agg[("rand_navi (stop cost 5)", 5.0)]["completed_pct"] == 0.0


def test_write_report_files(tmp_path) -> None:
    rows = [row("rand_navi", b, 100.0 - 5 * b, b == 0, int(b), 0.2) for b in (0.0, 2.5, 5.0)]
    rows.append(row("oracle", 0.0, 100.0, True, 0, 0.2))
    out = tmp_path / "closed_loop.md"
    write_report(rows, out, "navviz drive-bench ...", 120.0, ["a note"], jobs=2)
    md = out.read_text()
    assert "| rand_navi | 5 | 1 | 0 | 0-79 | 75.0 |" in md and "a note" in md  # 0 of 1: Wilson 0-79 %
    assert "sum to 4.0 min (2.0 min on 2 parallel jobs)" in md
    img = cv2.imread(str(tmp_path / "closed_loop.png"))
    assert img is not None and img.shape[0] > 200
    assert len(json.loads((tmp_path / "closed_loop.json").read_text())) == 4


def test_resume_keeps_every_finished_run_and_runs_none_twice(tmp_path, capsys) -> None:
    from navviz.cli import build_parser, main
    from navviz.commands.drive_cmds import bench_configs

    out = tmp_path / "closed_loop.md"
    notes = tmp_path / "notes.md"
    notes.write_text("Notes from a file.")
    argv = ["drive-bench", "--world-seeds", "0", "--route", "test", "--max-routes", "1", "--models", "geometric",
            "--gps-bias", "5", "--jobs", "1", "--notes-file", str(notes), "--resume", "--out", str(out)]
    (cfg,) = bench_configs(build_parser().parse_args(argv))
    mine = row("geometric", 5.0, 80.0, False, 1, 0.2) | {"config": cfg.to_dict()}
    other = row("rand_navi", 2.5, 100.0, True, 0, 0.2)  # a run of another bench (another model and bias)
    out.with_suffix(".json").write_text(json.dumps([mine, other]))
    assert main(argv) == 0
    assert "resuming: 2 runs kept (1 of this bench), 0 to do" in capsys.readouterr().out
    rows = json.loads(out.with_suffix(".json").read_text())
    assert [r["config"]["model"] for r in rows] == ["geometric", "rand_navi"]
    assert "Notes from a file." in out.read_text()
