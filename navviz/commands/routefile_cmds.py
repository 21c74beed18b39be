"""``navviz route``: give a session a drawn route (from a file or from the drive) or export it."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from navviz.errors import MapError, NavvizError
from navviz.session import Session
from navviz.session import layout as L

ROUTE_SUFFIXES = (".gpx", ".geojson", ".json", ".csv")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("route", help="set a session's drawn route from GPX / GeoJSON / CSV or the drive; export it",
                       description="Replace the session's drawn route with one read from a file (GPX, GeoJSON, or "
                       "CSV with lat,lon or x_m,y_m columns) or drawn from the driven path with a hand-drawing "
                       "error (--from-trajectory); heading labels are computed from its near-straight runs. The "
                       "route is saved atomically with history (route.history/) and the drive re-aligned at once, "
                       "keeping the hand pins that still fit. --to exports the route as GPX or GeoJSON.")
    p.add_argument("session", help="session folder")
    src = p.add_mutually_exclusive_group()
    src.add_argument("--from", dest="from_file", default=None, metavar="FILE", help="route file: .gpx, .geojson, .csv")
    src.add_argument("--from-trajectory", action="store_true", help="draw the route along the driven path")
    p.add_argument("--noise", type=float, default=2.0, metavar="M",
                   help="--from-trajectory: RMS hand-drawing error, metres (default 2)")
    p.add_argument("--seed", type=int, default=0, help="--from-trajectory: seed of the drawing error")
    p.add_argument("--to", default=None, metavar="FILE", help="export the (new) route as .gpx or .geojson")
    p.add_argument("--no-align", action="store_true", help="do not re-align after changing the route")
    p.set_defaults(func=run_route)


def _to_enu(session: Session):  # noqa: ANN202
    from navviz.sim.gps import lat_lon_to_enu

    origin = session.manifest.georef.origin_lat_lon
    return lambda ll: lat_lon_to_enu(ll, origin)


def route_xy_from_file(session: Session, path: Path) -> np.ndarray:
    """(K, 2) world metres of the route in ``path`` (GPX / GeoJSON / CSV)."""
    suffix = path.suffix.lower()
    if suffix not in ROUTE_SUFFIXES:
        raise MapError(path, f"unknown route file type {suffix!r}; expected {', '.join(ROUTE_SUFFIXES)}")
    if suffix == ".csv":
        from navviz.maps.routeio import read_route_csv

        coords = read_route_csv(path)
        return coords.xy_m if coords.xy_m is not None else _to_enu(session)(coords.lat_lon)
    from navviz.maps.routefile import read_route_file

    return _to_enu(session)(np.asarray(read_route_file(path).lat_lon, np.float64))


def _set_route(session: Session, xy_m: np.ndarray, source: str, align: bool) -> None:
    from navviz.route import current_revision, read_alignment, save_alignment, session_route_points
    from navviz.route.drawn import drawn_route_from_world, realign, route_revision, save_route

    folder = session.folder
    route = drawn_route_from_world(xy_m, session.manifest.georef, session.map_image.shape[:2], source)
    revision = route_revision(folder)
    saved = read_alignment(folder) if (folder / L.ALIGNMENT).is_file() else None
    settings = saved[0].settings if saved else None
    old_route = session_route_points(session, *(() if settings is None else (settings,))) if saved else None
    new_rev = save_route(folder, route, revision, source)
    print(f"{folder / L.ROUTE}: {len(route.points_px)} points, {len(route.heading_labels)} heading labels, "
          f"revision {new_rev} (from {source})")
    if not align:
        return
    r = realign(folder, saved[0].pins if saved else (), old_route, settings) if saved else None
    if r is None:
        from navviz.route import align_session

        al, kept, dropped = align_session(Session.open(folder)), (), ()
    else:
        al, kept, dropped = r.alignment, r.kept, r.dropped
    rev = save_alignment(folder, al, expected_revision=current_revision(folder))
    print(f"  re-aligned: {al.num_frames} frames, DTW cost {al.cost_m:.1f} m, alignment revision {rev}; "
          f"pins kept {len(kept)}, dropped {len(dropped)}"
          + ("".join(f"\n  dropped pin {p.frame}:{p.route_index} ({p.kind})" for p in dropped)))


def run_route(args: argparse.Namespace) -> int:
    session = Session.open(args.session)
    if args.from_file is None and not args.from_trajectory and args.to is None:
        raise NavvizError("give --from FILE, --from-trajectory or --to FILE")
    if args.to is not None and Path(args.to).suffix.lower() not in (".gpx", ".geojson", ".json"):
        raise MapError(args.to, "route export: expected a .gpx or .geojson file name")
    if args.from_file is not None:
        path = Path(args.from_file)
        _set_route(session, route_xy_from_file(session, path), str(path), not args.no_align)
    elif args.from_trajectory:
        from navviz.maps.handdrawn import route_from_trajectory

        xy = route_from_trajectory(np.asarray(session.poses_xyz_yaw[:, :2]), args.noise,
                                   np.random.default_rng(args.seed))
        _set_route(session, xy, f"trajectory, noise {args.noise:g} m, seed {args.seed}", not args.no_align)
    if args.to is not None:
        from navviz.maps.routeio import write_route_file
        from navviz.sim.gps import enu_to_lat_lon

        s = Session.open(session.folder)
        xy = s.manifest.georef.px_to_world(s.route.points_px)
        out = write_route_file(args.to, enu_to_lat_lon(xy, s.manifest.georef.origin_lat_lon), s.name)
        print(f"{out}: {len(xy)} route points")
    return 0
