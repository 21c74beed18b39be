"""The evaluation runs end to end on a tiny simulated drive, and its baseline behaves."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch

from navviz.cli import main
from navviz.evaluate.report import csv_text, markdown, tables
from navviz.evaluate.run import GEOMETRIC, EvalConfig, evaluate_sessions
from navviz.log.readback import read_rrd
from navviz.model import GeneratorConfig, Predictor, build_generator, save_checkpoint
from navviz.sim import SimConfig, simulate


@pytest.fixture(scope="module")
def tiny_drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("eval") / "tiny_demo"
    cfg = SimConfig(route="demo", frames=100, image_hw=(96, 192), laser_azimuth_steps=360,
                    cars=2, cyclists=1, pedestrians=4, drive_seed=3)
    return simulate(cfg, out)


def _tiny_model() -> Predictor:
    torch.manual_seed(0)
    return Predictor(build_generator(GeneratorConfig((32, 64), ngf=4, depth=5)))


def test_evaluation_end_to_end(tiny_drive: Path) -> None:
    cfg = EvalConfig(stride=20, gps_errors_m=(0.0, 8.0), curve_errors_m=(0.0, 2.0, 8.0))
    rec = evaluate_sessions([tiny_drive], {"tiny": _tiny_model()}, cfg)
    t = tables(rec, cfg)
    assert t["frames"] >= 3
    assert set(t["table_I"]) == {"tiny", GEOMETRIC}
    geo = t["iou_vs_gps_error"][GEOMETRIC]
    # the drawn route placed at the true pose overlaps the driven path; 8 m off it barely does
    assert geo["0"] > 20.0
    assert geo["8"] < geo["0"]
    nll = t["table_III_gps"][GEOMETRIC]
    assert nll["0"]["nll_5m"] < nll["8"]["nll_5m"]
    assert math.isclose(t["table_III"][GEOMETRIC]["prob_5m"], math.exp(-t["table_III"][GEOMETRIC]["nll_5m"]))
    # compliance probes exist at the junctions the simulator recorded
    assert rec.compliance and all(r["told"] in ("straight", "left", "right") for r in rec.compliance)
    comp = t["compliance"]["tiny"]  # an untrained model: the misses listed are exactly the probes not followed
    assert len(comp["misses"]) == round(comp["probes"] * (1 - comp["pct"] / 100)) > 0
    assert {(r["frame"], r["told"]) for r in comp["misses"]} == {(r["frame"], r["told"]) for r in rec.compliance
                                                              if r["model"] == "tiny" and not r["ok"]}
    for m, r in t["table_I"].items():  # the miss split accounts for every centre-line pixel cover_rate does not
        miss = t["cover_misses"][m]
        assert math.isclose(r["cover_rate_pct"] + miss["beyond_pct"] + miss["within_pct"], 100.0, abs_tol=1e-6)
        assert math.isclose(miss["beyond_obstacle_pct"] + miss["beyond_limit_pct"], miss["beyond_pct"], abs_tol=1e-6)
    for r in (r for r in rec.rows if math.isfinite(r["miss_beyond"])):  # each frame's beyond goes to one side
        assert r["miss_beyond_obstacle"] + r["miss_beyond_limit"] == r["miss_beyond"]
        assert 0.0 in (r["miss_beyond_obstacle"], r["miss_beyond_limit"])
    # the ceiling of the tiny model's 32x64 input: every evaluated frame, far above an untrained network
    ceil = t["ceiling"]["32x64"]
    assert ceil["frames"] == t["table_I"]["tiny"]["frames"] == len({r["frame"] for r in rec.ceiling})
    assert 70.0 < ceil["iou_pct"] < 100.0 and ceil["iou_pct"] > t["table_I"]["tiny"]["iou_pct"]
    md = markdown(t)
    assert "Where the centre line misses" in md
    assert "Ceiling at the network's 32x64 input" in md and f"IOU {ceil['iou_pct']:.2f} %" in md
    assert any(row.startswith("I_ceiling,label@32x64,precise,cover_rate_pct,") for row in csv_text(t).splitlines())
    lo, hi = comp["interval_95_pct"]  # the probes' 95 % interval holds the measured rate
    assert 0.0 <= lo < comp["pct"] < hi <= 100.0 or (comp["pct"] == 0.0 and lo == 0.0 < hi)
    assert f"| tiny | {comp['pct']:.1f} | {lo:.0f}-{hi:.0f} | {comp['probes']} |" in md
    assert any(row.startswith("compliance,tiny,junctions,interval_95_hi_pct,") for row in csv_text(t).splitlines())
    first = comp["misses"][0]
    assert f"{first['frame']}: {first['told']} -> {first['went'] or 'no path'}" in md
    assert sum(row.startswith("compliance_miss,tiny,") for row in csv_text(t).splitlines()) == len(comp["misses"])
    assert "Table I" in md and "(60.57)" not in md  # 'tiny' and 'geometric' have no paper row
    assert csv_text(t).splitlines()[0] == "table,model,condition,metric,ours,paper"


def test_cli_writes_report(tiny_drive: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    torch.manual_seed(0)
    save_checkpoint(tmp_path / "w" / "basic.safetensors", build_generator(GeneratorConfig((32, 64), ngf=4, depth=5)))
    out = tmp_path / "report.md"
    code = main(["evaluate", "--sessions", str(tiny_drive), "--weights", str(tmp_path / "w"), "--models", "basic",
                 "--stride", "40", "--json", "--out", str(out), "--rrd", str(tmp_path / "eval.rrd")])
    assert code == 0
    summary = read_rrd(tmp_path / "eval.rrd")
    assert any(e.startswith("evaluation/") and e.endswith("/basic/precise/iou") for e in summary.entities), summary.entities
    t = json.loads(capsys.readouterr().out)
    assert t["table_I"]["basic"]["paper"] == [60.57, 98.85, 8.91]
    assert out.is_file() and out.with_suffix(".csv").is_file()
    assert main(["evaluate", "--sessions", str(tiny_drive), "--weights", str(tmp_path / "w"), "--models", "nope"]) == 1


def test_honest_evaluation_runs_every_predictor_through_run_frame(tiny_drive: Path) -> None:
    """The honest additions: the gps_only condition for models and baselines alike, the
    trivial baselines as predictors among others, and the normalised likelihood."""
    cfg = EvalConfig(stride=25, gps_errors_m=(0.0,), curve_errors_m=(0.0,), honest=True, compliance=False)
    rec = evaluate_sessions([tiny_drive], {"tiny": _tiny_model()}, cfg)
    models = {r["model"] for r in rec.rows}
    assert {"tiny", GEOMETRIC} < models and len(models) >= 4  # + the trivial baselines
    gps_only = [r for r in rec.rows if r["condition"] == "gps_only"]
    assert {r["model"] for r in gps_only} == models
    assert all("nll_norm_5m" in r and "nll_norm_10m" in r for r in rec.rows)
    assert any(math.isfinite(r["nll_norm_5m"]) for r in rec.rows)
    precise = {r["model"]: r for r in rec.rows if r["condition"] == "precise" and r["frame"] == gps_only[0]["frame"]}
    geo_gps = next(r for r in gps_only if r["model"] == GEOMETRIC and r["frame"] == gps_only[0]["frame"])
    assert geo_gps["iou"] != precise[GEOMETRIC]["iou"]  # placed with the GPS fix, not the precise pose


def test_frames_of_two_drives_are_counted_apart(tiny_drive: Path, tmp_path: Path) -> None:
    """Frame numbers repeat across drives: the report counts (drive, frame) pairs and names the drives."""
    other = simulate(SimConfig(route="demo", frames=60, image_hw=(96, 192), laser_azimuth_steps=360, cars=1,
                               cyclists=0, pedestrians=1, drive_seed=4), tmp_path / "other_demo")
    cfg = EvalConfig(stride=20, gps_errors_m=(0.0,), curve_errors_m=(0.0,))
    one = tables(evaluate_sessions([tiny_drive], {"tiny": _tiny_model()}, cfg), cfg)
    both = tables(evaluate_sessions([tiny_drive, other], {"tiny": _tiny_model()}, cfg), cfg)
    assert one["frames"] == 5 and both["frames"] == 5 + 3, (one["frames"], both["frames"])
    assert both["sessions"] == ["tiny_demo", "other_demo"]


def test_the_ensemble_is_evaluated_as_the_mean_of_its_shipped_networks() -> None:
    from navviz.commands.evaluate_cmds import _load_models
    from navviz.model import ENSEMBLES, MeanPredictor

    models = _load_models(None, ["rand_navi", "rand_navi_ens"])
    ens = models["rand_navi_ens"]
    assert isinstance(ens, MeanPredictor) and list(models) == ["rand_navi", "rand_navi_ens"]
    assert ens.members[0] is models["rand_navi"]  # a member already loaded is shared
    assert len(ens.members) == len(ENSEMBLES["rand_navi_ens"])


def test_an_absent_shipped_ablation_is_skipped_and_an_absent_shipped_model_is_an_error(tmp_path, monkeypatch) -> None:  # noqa: ANN001
    """The default --models list skips a shipped ablation whose weights are absent (it raised
    the missing-weights error instead); a missing non-ablation still names its file."""
    import shutil

    import navviz.model
    from navviz.commands.evaluate_cmds import _load_models
    from navviz.model import WEIGHTS_DIR, CheckpointError

    for name in ("rand_navi", "bce_only"):
        for ext in (".safetensors", ".json"):
            shutil.copy(WEIGHTS_DIR / f"{name}{ext}", tmp_path / f"{name}{ext}")
    monkeypatch.setattr(navviz.model, "WEIGHTS_DIR", tmp_path)
    models = _load_models(None, ["rand_navi", "l1_only", "bce_only"])
    assert list(models) == ["rand_navi", "bce_only"]
    with pytest.raises(CheckpointError, match="basic.safetensors"):
        _load_models(None, ["basic"])
