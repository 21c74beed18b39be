"""``navviz evaluate``: the paper's tables on held-out drives, beside the paper's figures."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from navviz.errors import NavvizError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "evaluate", help="Tables I-III, IOU vs GPS error and junction compliance on test drives",
        description="Evaluate every shipped variant, the GAN-less ablations (l1_only: L1 alone; bce_only) and "
        "the geometric baseline "
        "(the drawn route placed with the erroneous pose) on held-out drives: Table I (precise pose), "
        "Table II (minor/moderate/hard offsets), Table III (trajectory NLL over 5 m / 10 m, also at GPS "
        "errors 0-8 m), IOU vs GPS error, and instruction compliance at junctions. --honest adds the GPS-only "
        "condition, the normalised likelihood nll_norm and the trivial baselines (docs/evaluation.md).")
    p.add_argument("--sessions", nargs="+", required=True, help="test session folders")
    p.add_argument("--weights", type=Path, default=None, help="folder of <variant>.safetensors (default: shipped)")
    p.add_argument("--models", nargs="+", default=None,
                   help="model names to evaluate (default: basic rand_navi rand_per and the baselines "
                        "l1_only bce_only, those present; also rand_navi_proc and the ensemble rand_navi_ens)")
    p.add_argument("--stride", type=int, default=10, help="evaluate every K-th frame (default 10)")
    p.add_argument("--max-frames", type=int, default=None, help="cap evaluated frames per session")
    p.add_argument("--seed", type=int, default=0, help="seed of the sampled offsets")
    p.add_argument("--honest", action="store_true",
                   help="add the GPS-only condition, the normalised likelihood nll_norm_5m / 10m and the trivial "
                   "baselines all_path, blank_instruction, lane_keep (JSON: models, default_model)")
    p.add_argument("--style", choices=("ahead", "whole"), default="ahead",
                   help="instruction style: ahead (what the shipped weights know) or whole (the whole route)")
    p.add_argument("--default-model", default=None, help="the model blank_instruction wraps (default: rand_navi)")
    p.add_argument("--geometric-route-error", type=float, default=None, metavar="M",
                   help="the geometric baseline's route: the driven path redrawn with this RMS error, metres "
                   "(default: the drive's own drawn route, the same one the instruction shows)")
    p.add_argument("--json", action="store_true", help="print the tables as JSON")
    p.add_argument("--out", type=Path, default=None, help="write a Markdown report here (and .csv, .json beside)")
    p.add_argument("--rrd", type=Path, default=None, help="also log the evaluation to this Rerun .rrd file")
    p.set_defaults(func=run)


def _load_models(weights: Path | None, names: list[str] | None) -> dict:
    from navviz.frame import Predictors
    from navviz.model import ABLATIONS, ENSEMBLES, SHIPPED, WEIGHTS_DIR, Predictor, shipped_weights

    names = names or list(SHIPPED)
    shipped = Predictors()  # loads each shipped network once: an ensemble shares its members with their own rows
    models: dict = {}
    for n in names:
        if n in ENSEMBLES and weights is None:
            models[n] = shipped.model(n)
            continue
        if weights is None and n in ABLATIONS and not (WEIGHTS_DIR / f"{n}.safetensors").is_file():
            continue  # a shipped ablation may be absent: skipped (shipped_weights would raise)
        path = (weights / f"{n}.safetensors") if weights else shipped_weights(n)
        if path.is_file():
            models[n] = Predictor.load(path) if weights else shipped.model(n)
        else:
            raise NavvizError(f"{path}: no weights for model {n!r}")
    return models


def run(args: argparse.Namespace) -> int:
    from navviz.evaluate.report import csv_text, markdown, tables
    from navviz.evaluate.run import EvalConfig, evaluate_sessions

    if args.stride < 1 or (args.max_frames is not None and args.max_frames < 1):
        raise NavvizError(f"--stride and --max-frames must be >= 1, got {args.stride} and {args.max_frames}")
    cfg = EvalConfig(stride=args.stride, max_frames=args.max_frames, seed=args.seed, honest=args.honest,
                     instruction_style=args.style, default_model=args.default_model,
                     geometric_route_error_m=args.geometric_route_error)
    models = _load_models(args.weights, args.models)
    rec = evaluate_sessions([Path(s) for s in args.sessions], models, cfg)
    t = tables(rec, cfg)
    md = markdown(t)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(md)
        args.out.with_suffix(".csv").write_text(csv_text(t))
        args.out.with_suffix(".json").write_text(json.dumps(t, indent=1))
    if args.rrd:
        from navviz.log.evaluation import log_evaluation_file

        log_evaluation_file(args.rrd, rec.rows, rec.compliance)
    print(json.dumps(t, indent=1) if args.json else md)
    return 0
