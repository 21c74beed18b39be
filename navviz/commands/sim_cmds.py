"""``navviz simulate`` and ``navviz preview``: make a synthetic drive and look at one frame."""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from navviz.sim.config import LAYOUTS, ROUTE_NAMES, SimConfig


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate", help="simulate a drive on the procedural campus and write it as a session",
        description=(
            "Simulate a drive on the procedural campus (roads, junctions, buildings, trees, parked and "
            "moving cars, cyclists, pedestrians) with a camera, a VLP-16-like laser, precise poses and a "
            "drifting low-cost GPS, plus a web-map-style plan view with the route drawn on it by hand. "
            "The same seeds give the same session. Two world layouts: grid-v1 (default; the legacy grid the "
            "shipped weights were trained on: the world seed jitters it and places the objects, the topology "
            "and the routes are the same in every world) and proc-v1 (the seed draws a whole road network "
            "over more than 1 km^2: irregular and angled blocks, curves, T / X / Y junctions, dead ends, "
            "roundabouts, three road widths; every named route is planned on that world's graph). "
            "tour: a planned route with --decisions junction decisions (both layouts). Routes on grid-v1: demo (55 s: "
            "T-junctions and a crossroad; about 40 s of CPU to generate), train (a loop that only turns left; one lap per drive seed), "
            "train_cw / train_fig / train_zig (training tours that turn right, go straight through junctions that "
            "offer turns, and mix both), test (a longer tour that also turns right and uses the curved road)."
        ),
    )
    p.add_argument("--world-seed", type=int, default=0, help="the campus layout (default 0)")
    p.add_argument("--route", choices=ROUTE_NAMES, default="demo", help="which route to drive (default demo)")
    p.add_argument("--layout", choices=LAYOUTS, default=SimConfig.layout,
                   help="world layout: grid-v1 (legacy, default) or proc-v1 (procedural road networks)")
    p.add_argument("--decisions", type=int, default=SimConfig.decisions, metavar="N",
                   help="junction decisions of --route tour (default %(default)s)")
    p.add_argument("--drive-seed", type=int, default=0, help="traffic, appearance, GPS noise, route drawing (default 0)")
    p.add_argument("--frames", type=int, default=None, help="cap on the number of 10 Hz frames (default: route's own)")
    p.add_argument("--gps-bias-sigma", type=float, default=SimConfig.gps_bias_sigma_m, metavar="M",
                   help="drifting GPS bias per axis, metres (default %(default)s)")
    p.add_argument("--gps-noise-sigma", type=float, default=SimConfig.gps_noise_sigma_m, metavar="M",
                   help="GPS white noise per axis, metres (default %(default)s)")
    p.add_argument("--route-error", type=float, default=SimConfig.route_error_m, metavar="M",
                   help="RMS error of the hand-drawn route, metres (default %(default)s)")
    p.add_argument("--image-hw", type=int, nargs=2, default=SimConfig.image_hw, metavar=("H", "W"),
                   help="camera image size (default 314 648)")
    p.add_argument("--out", required=True, help="session folder to write, e.g. sessions/demo")
    p.add_argument("--overwrite", action="store_true", help="replace an existing session at --out")
    p.add_argument("--osm-out", default=None, metavar="FILE.osm",
                   help="also write the campus as OpenStreetMap data (.osm XML or .osm.pbf), for navviz map --osm")
    p.set_defaults(func=run_simulate)
    p = sub.add_parser("preview", help="one frame as a PNG: camera with laser points beside the map with route",
                       description="Write one frame of a session as a PNG: the camera image with the laser "
                       "points projected on it (coloured by range) beside the map crop with the drawn route, "
                       "the driven trajectory and the GPS fixes.")
    p.add_argument("session", help="session folder")
    p.add_argument("--frame", type=int, default=0, help="frame index (default 0)")
    p.add_argument("--out", required=True, help="PNG file to write")
    p.set_defaults(func=run_preview)


def run_simulate(args: argparse.Namespace) -> int:
    from navviz.sim.simulate import simulate

    cfg = SimConfig(world_seed=args.world_seed, route=args.route, layout=args.layout, decisions=args.decisions,
                    drive_seed=args.drive_seed, frames=args.frames,
                    gps_bias_sigma_m=args.gps_bias_sigma, gps_noise_sigma_m=args.gps_noise_sigma,
                    route_error_m=args.route_error, image_hw=tuple(args.image_hw))
    if args.osm_out is not None:
        from navviz.maps.osm import check_osm_suffix

        check_osm_suffix(Path(args.osm_out))  # before minutes of simulation, not after
    t0 = time.perf_counter()
    out = simulate(cfg, Path(args.out), overwrite=args.overwrite, progress=True)
    print(f"{out}: simulated in {time.perf_counter() - t0:.1f} s")
    if args.osm_out is not None:
        from navviz.maps.geodesy import enu_to_lat_lon
        from navviz.session import Session
        from navviz.sim.osmout import write_world_osm
        from navviz.sim.world import build_world

        origin = Session.open(out).manifest.georef.origin_lat_lon
        osm = write_world_osm(build_world(cfg.world_seed, cfg.layout), Path(args.osm_out), lambda xy: enu_to_lat_lon(xy, origin))
        print(f"{osm}: the campus as OpenStreetMap data (origin {origin[0]:.6f}, {origin[1]:.6f})")
    return 0


def run_preview(args: argparse.Namespace) -> int:
    from navviz.sim.preview import write_preview

    print(write_preview(args.session, args.frame, Path(args.out)))
    return 0
