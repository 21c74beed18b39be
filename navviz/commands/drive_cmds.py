"""``navviz drive`` (one closed-loop run) and ``navviz drive-bench`` (many, in parallel)."""

from __future__ import annotations

import argparse
from pathlib import Path

from navviz.drive.config import BASELINES, DriveConfig, DriveError

MODEL_HELP = "a shipped model (basic, rand_navi, rand_per, ...), or geometric | oracle | blank"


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
    p.add_argument("--model", default="rand_navi", help=f"{MODEL_HELP} (default rand_navi)")
    p.add_argument("--gps-bias", type=float, default=DriveConfig.gps_bias_m, metavar="M",
                   help="drifting GPS bias, standard deviation per axis, metres (default %(default)s)")
    p.add_argument("--seed", type=int, default=0, help="traffic, GPS noise, route drawing (default 0)")
    p.add_argument("--out", default=None, help="write the run as a session folder, e.g. sessions/drive_0")
    p.add_argument("--overwrite", action="store_true", help="replace an existing session at --out")
    p.add_argument("--no-interventions", action="store_true", help="nobody takes over (the vehicle may leave the map)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run_drive_cmd)


def add_run_flags(p: argparse.ArgumentParser) -> None:
    """Flags shared by ``drive`` and ``drive-bench``."""
    p.add_argument("--world-seed", type=int, default=0, help="the campus (default 0)")
    p.add_argument("--localization", choices=("gps", "pose"), default="gps",
                   help="centre the instruction on the GPS estimate (default) or the precise pose")
    p.add_argument("--max-s", type=float, default=DriveConfig.max_s, metavar="SECONDS",
                   help="simulated time limit per run (default %(default)s)")
    p.add_argument("--image-hw", type=int, nargs=2, default=DriveConfig.image_hw, metavar=("H", "W"),
                   help="camera image size (default 314 648)")


def config_from(args: argparse.Namespace, **over) -> DriveConfig:
    kw = dict(world_seed=args.world_seed, localization=args.localization, max_s=args.max_s,
              image_hw=tuple(args.image_hw))
    kw |= over
    return DriveConfig(**kw)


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


__all__ = ["BASELINES", "register"]
