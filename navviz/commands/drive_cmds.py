"""``navviz drive`` (one closed-loop run) and ``navviz drive-bench`` (many, in parallel)."""

from __future__ import annotations

import argparse
from pathlib import Path

from navviz.drive.config import BASELINES, HEADING_SOURCES, DriveConfig, DriveError

MODEL_HELP = ("a shipped model (rand_navi_ens: the mean of rand_navi and rand_navi_proc; basic, rand_navi, "
              "rand_per, ...), or geometric | oracle | blank")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "drive", help="drive a route in closed loop on the learned cost map, from low-cost GPS alone",
        description=(
            "Closed-loop driving: each 0.1 s step the simulator renders camera and laser at the vehicle's pose, "
            "the low-cost GPS gives a fix (2 Hz, drifting bias), the instruction is cropped at the position "
            "estimate (no precise pose, no alignment: progress along the route is tracked online from GPS, speed "
            "and the route), the model predicts the path, the cost map and lattice planner pick a path and pure "
            "pursuit drives it; traffic and pedestrians react. A safety driver puts the vehicle back on the route "
            "when it is lost, off the road or stuck (an intervention). Scored like a driving benchmark; with --out "
            "the run is a session the web tool replays and export-rrd logs. Baselines: geometric (the drawn route "
            "placed at the GPS estimate), oracle (the true lane at the precise pose), blank (no path at all)."
        ),
    )
    add_run_flags(p)
    p.add_argument("--route", default="test", help="a named route (test, demo, ...) or nodes 'i,j;i,j;...' (default test)")
    p.add_argument("--model", default=DriveConfig.model, help=f"{MODEL_HELP} (default %(default)s)")
    p.add_argument("--gps-bias", type=float, default=DriveConfig.gps_bias_m, metavar="M",
                   help="drifting GPS bias, standard deviation per axis, metres (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="traffic, GPS noise, route drawing (default 0)")
    p.add_argument("--out", default=None, help="write the run as a session folder, e.g. sessions/drive_0")
    p.add_argument("--overwrite", action="store_true", help="replace an existing session at --out")
    p.add_argument("--no-interventions", action="store_true", help="nobody takes over (the vehicle may leave the map)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_drive_cmd)
    p = sub.add_parser(
        "drive-bench", help="closed-loop runs over many routes, models and GPS biases, in parallel; writes the report",
        description=(
            "Drive every (route, model, GPS bias) in closed loop, in parallel worker processes (--jobs), or on a "
            "Dask cluster with --engine dask (a local cluster of --jobs workers, or --address of a running "
            "scheduler). Routes: the legs of --route (--leg-nodes nodes each) in every --world-seeds world. "
            "oracle ignores the GPS and runs once per route. Writes the report (Markdown, a PNG plot of completion "
            "vs GPS bias, and every run's summary as JSON)."
        ),
    )
    add_run_flags(p)
    p.add_argument("--world-seeds", type=int, nargs="+", default=[8, 9], help="worlds to drive in (default 8 9)")
    p.add_argument("--route", default="test", help="the named route whose legs are driven (default test)")
    p.add_argument("--leg-nodes", type=int, default=3, help="road-grid nodes per leg (default 3; 0: the whole route)")
    p.add_argument("--models", nargs="+", default=[DriveConfig.model, "geometric", "oracle"],
                   help=f"{MODEL_HELP} (default %(default)s)")
    p.add_argument("--gps-bias", type=float, nargs="+", default=[0.0, 2.5, 5.0], metavar="M",
                   help="GPS bias levels, standard deviation per axis, metres (default 0 2.5 5)")
    p.add_argument("--seed", type=int, default=0, help="traffic, GPS noise, route drawing (default 0)")
    p.add_argument("--max-routes", type=int, default=None, help="drive only the first N routes")
    p.add_argument("--around-junction", type=float, nargs=2, default=None, metavar=("BEFORE", "AFTER"),
                   help="drive each leg only from BEFORE metres before its junction decision to AFTER metres "
                        "after it (default: the whole leg)")
    p.add_argument("--jobs", type=int, default=2, help="parallel runs (default 2)")
    p.add_argument("--engine", choices=("process", "dask"), default="process", help="where the runs go (default process)")
    p.add_argument("--address", default=None, help="with --engine dask: a running scheduler (default: a local cluster)")
    p.add_argument("--sessions", default=None, help="also write every run as a session under this folder")
    p.add_argument("--out", required=True, help="report file, e.g. reports/closed_loop.md")
    p.add_argument("--notes-file", default=None, metavar="MD",
                   help="a Markdown file whose text goes into the report (what the figures mean, findings)")
    p.add_argument("--resume", action="store_true",
                   help="keep every finished run already in the report's .json, do this bench's runs not among them")
    p.set_defaults(func=run_bench_cmd)


def add_run_flags(p: argparse.ArgumentParser) -> None:
    """Flags shared by ``drive`` and ``drive-bench``."""
    p.add_argument("--world-seed", type=int, default=0, help="the campus (default 0)")
    p.add_argument("--layout", choices=("grid-v1", "proc-v1"), default="grid-v1",
                   help="world layout: grid-v1 (what the shipped weights know) or proc-v1 (procedural networks)")
    p.add_argument("--localization", choices=("gps", "pose"), default="gps",
                   help="centre the instruction on the GPS estimate (default) or the precise pose")
    p.add_argument("--max-s", type=float, default=DriveConfig.max_s, metavar="SECONDS",
                   help="simulated time limit per run (default %(default)s)")
    p.add_argument("--image-hw", type=int, nargs=2, default=DriveConfig.image_hw, metavar=("H", "W"),
                   help="camera image size (default 314 648)")
    p.add_argument("--rate-hz", type=float, default=DriveConfig.rate_hz, help="control and sensor rate (default 10)")
    p.add_argument("--laser-azimuth", type=int, default=DriveConfig.laser_azimuth_steps,
                   help="laser columns per turn (default 1800)")
    p.add_argument("--weights", default=None, metavar="DIR",
                   help="a folder of <model>.safetensors (e.g. artifacts/weights-proc) instead of the shipped weights")
    p.add_argument("--style", choices=("ahead", "whole"), default=None,
                   help="instruction style (default: the model's own, from the JSON beside its weights; else ahead)")
    p.add_argument("--unseen-p", type=float, default=DriveConfig.unseen_p, metavar="P",
                   help=f"the planner's prior for cost-map cells nobody has seen (default {DriveConfig.unseen_p}; "
                        "the frame-by-frame evaluation's cost map uses 0.5)")
    p.add_argument("--stop-cost", type=float, default=DriveConfig.stop_cost_per_m, metavar="C",
                   help=f"the planner's cost of each metre not driven after a stop before an obstacle (default "
                        f"{DriveConfig.stop_cost_per_m:g}; the web tool's planner uses 5: it then stops rather than "
                        "drive on ground of path probability below e^-1)")
    p.add_argument("--heading", choices=HEADING_SOURCES, default=DriveConfig.heading,
                   help="turn the instruction to the vehicle's low-cost compass (default) or to the drawn "
                        "route's heading at the progress estimate (the reports before 2026-12-24)")
    p.add_argument("--compass-bias-deg", type=float, default=DriveConfig.compass_bias_deg, metavar="DEG",
                   help="the compass's drifting bias, standard deviation (default %(default)s)")
    p.add_argument("--compass-noise-deg", type=float, default=DriveConfig.compass_noise_deg, metavar="DEG",
                   help="the compass's white noise per step (default %(default)s)")


def config_from(args: argparse.Namespace, **over) -> DriveConfig:
    """The DriveConfig of the shared flags and ``over`` (model, route, bias ...); the style is
    the model's own unless ``--style`` says otherwise."""
    from navviz.drive.decide import check_model, model_style

    kw = dict(world_seed=args.world_seed, layout=args.layout, localization=args.localization, max_s=args.max_s,
              image_hw=tuple(args.image_hw), rate_hz=args.rate_hz, laser_azimuth_steps=args.laser_azimuth,
              unseen_p=args.unseen_p, stop_cost_per_m=args.stop_cost, heading=args.heading,
              compass_bias_deg=args.compass_bias_deg,
              compass_noise_deg=args.compass_noise_deg)
    kw |= over
    model = str(kw.get("model", DriveConfig.model))
    weights = None if model in BASELINES else args.weights
    check_model(model, weights)
    style = args.style or model_style(model, weights)
    return DriveConfig(**(kw | {"weights": weights, "style": style}))


def run_drive_cmd(args: argparse.Namespace) -> int:
    import json

    from navviz.drive.loop import run_drive

    cfg = config_from(args, route=args.route, model=args.model, gps_bias_m=args.gps_bias, seed=args.seed,
                      interventions=not args.no_interventions)
    res = run_drive(cfg, Path(args.out) if args.out else None, overwrite=args.overwrite, progress=not args.json)
    if args.json:
        print(json.dumps(res.summary(), indent=1))
    else:
        s = res.score
        print(f"{cfg.model} on {cfg.route} (world {cfg.world_seed}, GPS bias {cfg.gps_bias_m:g} m): {res.status}; "
              f"completion {s.completion_pct:.1f} %, wrong turns {s.wrong_turns}, collisions vehicle/pedestrian/"
              f"building {s.collisions_vehicle}/{s.collisions_pedestrian}/{s.collisions_building}, off-road "
              f"{s.off_road_s:.1f} s, left of centre {s.left_of_centre_s:.1f} s, mean speed {s.mean_speed_mps:.1f} "
              f"m/s, interventions {s.interventions} ({s.interventions_per_km:.1f}/km); {res.wall_s:.0f} s wall")
        if args.out:
            print(f"session: {args.out}")
    if res.partial:
        where = f"; partial result kept in {args.out} (drive/summary.json)" if args.out else ""
        raise DriveError(f"run stopped after {res.score.duration_s:.1f} s: {res.status}{where}")
    return 0


def bench_configs(args: argparse.Namespace) -> list[DriveConfig]:
    """Every run of a bench: routes x models x biases (oracle once per route)."""
    import itertools

    from navviz.drive.routes import around_decision, parse_nodes, plan_route, road_graph, route_legs

    per_world = []
    for w in args.world_seeds:
        graph = road_graph(w, args.layout)
        legs = route_legs(args.route, args.leg_nodes, graph, w) if args.leg_nodes else \
            [";".join(f"{i},{j}" for i, j in parse_nodes(args.route, graph, w))]
        per_world.append([(w, leg) for leg in legs])
    mixed = itertools.zip_longest(*per_world)  # worlds interleaved
    routes = [r for legs in mixed for r in legs if r is not None][:args.max_routes]
    out = []
    for w, leg in routes:
        span = {}
        if args.around_junction:
            graph = road_graph(w, args.layout)
            start, margin = around_decision(plan_route(graph, leg, w), graph, leg, w, *args.around_junction)
            span = {"start_m": round(start, 1), "end_margin_m": round(margin, 1)}
        for m in args.models:
            for b in ([0.0] if m == "oracle" else args.gps_bias):
                out.append(config_from(args, world_seed=w, route=leg, model=m, gps_bias_m=b, seed=args.seed, **span))
    return out


def run_bench_cmd(args: argparse.Namespace) -> int:
    import shlex
    import sys
    import time

    from navviz.drive.report import write_report
    from navviz.drive.runner import jobs_for, run_many

    configs = bench_configs(args)
    t0 = time.perf_counter()
    done: list[dict] = []
    if args.resume and Path(args.out).with_suffix(".json").is_file():
        import json

        old = json.loads(Path(args.out).with_suffix(".json").read_text())
        done = [r for r in old if r["score"] is not None]  # every finished run stays in the report
        kept = [DriveConfig.from_dict(r["config"]) for r in done]
        mine = sum(c in kept for c in configs)
        configs = [c for c in configs if c not in kept]
        print(f"resuming: {len(done)} runs kept ({mine} of this bench), {len(configs)} to do")
    total = len(configs) + len(done)
    cmd = "navviz " + " ".join(shlex.quote(a) for a in sys.argv[1:])
    notes = [f"GPS bias: the drifting bias of the low-cost GPS, standard deviation per axis (plus "
             f"{DriveConfig.gps_noise_m:g} m white noise, fixes at {DriveConfig.gps_rate_hz:g} Hz); camera "
             f"{args.image_hw[0]}x{args.image_hw[1]}, control at {args.rate_hz:g} Hz, localization "
             f"`{args.localization}`, instruction turned to the "
             + (f"compass ({args.compass_bias_deg:g} deg drifting bias, {args.compass_noise_deg:g} deg noise)"
                if args.heading == "compass" else "route's heading at the progress estimate")
             + f", planner stop cost {args.stop_cost:g} per metre not driven, time limit {args.max_s:g} s per run; weights "
             f"{'`' + args.weights + '`' if args.weights else 'shipped (navviz/weights)'}, instruction style "
             f"{args.style or 'each model its own'}."]

    if args.notes_file:
        try:
            notes.append(Path(args.notes_file).read_text().strip())
        except OSError as exc:
            raise DriveError(f"{args.notes_file}: cannot read the notes ({exc.strerror})") from None

    def show(row: dict) -> None:
        done.append(row)
        c, s = row["config"], row["score"]
        figure = f"completion {s['completion_pct']:.0f} %" if s else ""
        print(f"[{len(done)}/{total}] {c['model']} w{c['world_seed']} {c['route']} b{c['gps_bias_m']:g}: "
              f"{row['status']} {figure} ({row['wall_s']:.0f} s)", flush=True)
        report()  # kept as it goes

    def report() -> None:
        todo = [] if len(done) == total else [f"**Incomplete**: {len(done)} of {total} runs so far."]
        write_report(done, Path(args.out), cmd, time.perf_counter() - t0, notes + todo, args.jobs)

    run_many(jobs_for(configs, Path(args.sessions) if args.sessions else None), args.jobs, args.engine,
             args.address, show)
    if not configs:  # a resumed bench with nothing left to run: the report with these notes
        report()
    print(f"{args.out}: {len(done)} runs in {(time.perf_counter() - t0) / 60:.1f} min")
    return 0


__all__ = ["BASELINES", "register"]
