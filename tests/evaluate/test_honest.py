"""The honest evaluation (issue 18) end to end on a tiny simulated drive: the GPS-only condition,
the normalised likelihood beside the paper's, and the trivial baselines in every table."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch

from navviz.cli import main
from navviz.evaluate.likelihood import CHANCE_NLL
from navviz.evaluate.report import markdown, tables
from navviz.evaluate.run import GEOMETRIC, EvalConfig, evaluate_sessions
from navviz.model import GeneratorConfig, Predictor, build_generator, save_checkpoint
from navviz.sim import SimConfig, simulate

TRIVIAL = {"all_path", "blank_instruction", "lane_keep"}


@pytest.fixture(scope="module")
def tiny_drive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("honest") / "tiny_demo"
    cfg = SimConfig(route="demo", frames=100, image_hw=(96, 192), laser_azimuth_steps=360,
                    cars=2, cyclists=1, pedestrians=4, drive_seed=3)
    return simulate(cfg, out)


def _tiny_model() -> Predictor:
    torch.manual_seed(0)
    return Predictor(build_generator(GeneratorConfig((32, 64), ngf=4, depth=5)))


@pytest.mark.parametrize("style", ["ahead", "whole"])
def test_every_table_carries_the_trivial_baselines_and_gps_only(tiny_drive: Path, style: str) -> None:
    cfg = EvalConfig(stride=25, gps_errors_m=(0.0,), curve_errors_m=(0.0,), honest=True, instruction_style=style,
                     default_model="tiny")
    rec = evaluate_sessions([tiny_drive], {"tiny": _tiny_model()}, cfg)
    t = tables(rec, cfg)
    assert set(t["models"]) == {"tiny", GEOMETRIC} | TRIVIAL and t["default_model"] == "tiny"
    for table in ("table_I", "table_II", "table_III", "gps_only", "table_III_norm"):
        assert TRIVIAL <= set(t[table]), table
    assert {r["condition"] for r in rec.rows} >= {"precise", "gps_only"}
    for m, by in t["table_III_norm"].items():
        for c in ("precise", "gps_only"):
            assert 0.0 < by[c]["nll_norm_5m"] < 10.0 and 0.0 < by[c]["nll_norm_10m"] < 10.0, (m, c)
    # the paper's figure crowns the map that says nothing; the normalised one gives it about chance
    assert t["table_III"]["all_path"]["nll_5m"] < 0.01
    assert t["table_III"]["all_path"]["nll_5m"] < t["table_III"]["tiny"]["nll_5m"]
    assert t["table_III"]["all_path"]["nll_5m"] <= t["table_III"]["lane_keep"]["nll_5m"]
    chance = t["chance_nll_norm"]
    assert 0.0 < chance["10m"] <= CHANCE_NLL
    assert abs(t["table_III_norm"]["all_path"]["precise"]["nll_norm_10m"] - chance["10m"]) < 0.3
    # the road under the vehicle overlaps the driven path far better than the whole image does
    assert t["table_I"]["lane_keep"]["iou_pct"] > t["table_I"]["all_path"]["iou_pct"]
    assert t["gps_only"]["lane_keep"]["iou_pct"] > t["gps_only"]["all_path"]["iou_pct"]
    assert {r["model"] for r in rec.compliance} >= TRIVIAL
    md = markdown(t)
    assert "GPS-only localization" in md and "nll_norm_5m" in md and "blank_instruction" in md


def test_the_legacy_evaluation_is_unchanged_without_the_flag(tiny_drive: Path) -> None:
    cfg = EvalConfig(stride=50, gps_errors_m=(0.0,), curve_errors_m=(0.0,))
    rec = evaluate_sessions([tiny_drive], {"tiny": _tiny_model()}, cfg)
    t = tables(rec, cfg)
    assert set(t["models"]) == {"tiny", GEOMETRIC} and "default_model" not in t and "gps_only" not in t
    assert not any(k.startswith("nll_norm") for r in rec.rows for k in r)


def test_the_cli_names_the_models_and_the_default(tiny_drive: Path, tmp_path: Path,
                                                  capsys: pytest.CaptureFixture[str]) -> None:
    gen = build_generator(GeneratorConfig((32, 64), ngf=4, depth=5))
    save_checkpoint(tmp_path / "rand_navi.safetensors", gen)
    rc = main(["evaluate", "--sessions", str(tiny_drive), "--weights", str(tmp_path), "--models", "rand_navi",
               "--stride", "50", "--honest", "--json"])
    assert rc == 0
    t = json.loads(capsys.readouterr().out)
    assert t["default_model"] == "rand_navi"
    assert set(t["models"]) == {"rand_navi", GEOMETRIC} | TRIVIAL
    assert math.isfinite(t["chance_nll_norm"]["5m"]) and math.isfinite(t["chance_nll_norm"]["10m"])


def test_the_geometric_route_error_is_the_users(tiny_drive: Path) -> None:
    """Redrawn without error the geometric baseline lies on the driven path; the drive's own
    drawn route (2 m RMS) lies beside it, and a 6 m redraw further still."""
    iou = {}
    for err in (None, 0.0, 6.0):
        cfg = EvalConfig(stride=25, gps_errors_m=(0.0,), curve_errors_m=(0.0,), compliance=False,
                         geometric_route_error_m=err)
        t = tables(evaluate_sessions([tiny_drive], {"tiny": _tiny_model()}, cfg), cfg)
        iou[err] = t["table_I"][GEOMETRIC]["iou_pct"]
    assert iou[0.0] > 50.0
    assert iou[0.0] > iou[None] + 5.0
    assert iou[6.0] < iou[0.0] - 5.0
