"""``navviz map`` and ``navviz route``: a map (an image with its world file, or rendered from
OpenStreetMap) or a drawn route (GPX / GeoJSON / CSV, or drawn along the drive) for an existing
(e.g. imported) session. A changed map or route marks the saved alignment stale, unless
``navviz route --align`` re-solves it at once."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from navviz.commands.import_cmds import add_map_args, map_spec_of
from navviz.errors import MapError, NavvizError
from navviz.maps.render import STYLES
from navviz.session import Session
from navviz.session import layout as L


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("map", help="give a session a plan-view map: an image + world file, or from OpenStreetMap",
                       description="Give a session a plan-view map, either an image with its ESRI world file (.pgw) "
                       "in any CRS pyproj reads, or rendered around the drive from an OpenStreetMap file (--osm: "
                       ".osm XML or .osm.pbf read with pyosmium, web-map style, with the road graph map/roadgraph.json "
                       "whose junctions fake instructions use). The drawn route keeps its world position "
                       "(re-expressed in the new map's pixels); a saved alignment is marked stale.")
    p.add_argument("session", help="session folder")
    add_map_args(p)
    p.add_argument("--osm", type=Path, default=None, metavar="FILE.osm", help="OpenStreetMap file (.osm or .osm.pbf)")
    p.add_argument("--style", choices=STYLES, default="web", help="--osm: web (default) web-map colours; plain: grey roads")
    p.add_argument("--px-per-m", type=float, default=2.0, metavar="K", help="--osm: map pixels per metre (default 2)")
    p.add_argument("--margin", type=float, default=60.0, metavar="M", help="--osm: map extent beyond the drive (60 m)")
    p.set_defaults(func=run_map)
    r = sub.add_parser("route", help="set a session's drawn route (GPX / GeoJSON / CSV / the drive) or export it",
                       description="Replace the session's drawn route by a GPX track/route, a GeoJSON LineString or "
                       "a CSV (lat,lon or x_m,y_m columns), discretised every --spacing metres, or by one drawn along "
                       "the driven path with a hand-drawing error (--from-trajectory); heading labels are put on its "
                       "near-straight runs. The route is saved atomically with history (route.history/). A saved "
                       "alignment is marked stale, or re-solved at once with --align (keeping the pins that still "
                       "fit). --to exports the route as GPX or GeoJSON.")
    r.add_argument("session", help="session folder")
    src = r.add_mutually_exclusive_group()
    src.add_argument("--from", dest="from_file", type=Path, default=None, metavar="FILE",
                     help="route file: .gpx, .geojson or .csv")
    src.add_argument("--from-trajectory", action="store_true", help="draw the route along the driven path")
    r.add_argument("--spacing", type=float, default=5.0, metavar="M", help="--from: vertex spacing, metres (default 5)")
    r.add_argument("--noise", type=float, default=2.0, metavar="M",
                   help="--from-trajectory: RMS hand-drawing error, metres (default 2)")
    r.add_argument("--seed", type=int, default=0, help="--from-trajectory: seed of the drawing error")
    r.add_argument("--align", action="store_true", help="re-align the drive on the new route now")
    r.add_argument("--to", type=Path, default=None, metavar="FILE", help="export the (new) route as .gpx or .geojson")
    r.set_defaults(func=run_route)


def run_map(args: argparse.Namespace) -> int:
    spec = map_spec_of(args)
    if spec is not None and args.osm is not None:
        raise NavvizError("give either --osm FILE or --map/--map-world/--map-crs, not both")
    if args.osm is not None:
        return _run_osm_map(args)
    from navviz.maps.session_edit import set_map_from_world_file

    if spec is None:
        raise NavvizError("give --map FILE.png --map-world FILE.pgw --map-crs CRS, or --osm FILE.osm")
    out, stale = set_map_from_world_file(args.session, spec.image, spec.world_file, spec.crs)
    print(f"{out}: placed from {spec.image} ({spec.crs})" + ("; the saved alignment is now marked stale" if stale else ""))
    return 0


def _run_osm_map(args: argparse.Namespace) -> int:
    from navviz.maps.geodesy import LocalFrame
    from navviz.maps.install import install_map
    from navviz.maps.osm import read_osm
    from navviz.maps.osmmap import osm_map

    session = Session.open(args.session)
    osm = read_osm(args.osm)
    frame = LocalFrame(*session.manifest.georef.origin_lat_lon)
    drive = np.asarray(session.poses_xyz_yaw[:, :2])
    m = osm_map(osm, frame.to_enu, drive, args.px_per_m, args.margin, args.style)
    out, stale = install_map(session.folder, m.image, m.world_from_map_px, m.graph, osm.path)
    h, w = m.image.shape[:2]
    print(f"{out}: {w} x {h} px at {args.px_per_m:g} px/m from {osm.path.name} ({len(osm.ways)} ways); road graph: "
          f"{len(m.graph.edges)} roads, {len(m.graph.junctions)} junctions"
          + ("; the saved alignment is now marked stale" if stale else ""))
    return 0


def _route_xy(session: Session, args: argparse.Namespace) -> tuple[np.ndarray, str]:
    """(K, 2) world metres of the new route and where it came from."""
    if args.from_trajectory:
        from navviz.maps.handdrawn import route_from_trajectory

        xy = route_from_trajectory(np.asarray(session.poses_xyz_yaw[:, :2]), args.noise, np.random.default_rng(args.seed))
        return xy, f"the drive (hand-drawing noise {args.noise:g} m, seed {args.seed})"
    from navviz.maps.routefile import resample_polyline
    from navviz.maps.routeio import route_xy_from_file

    if not args.spacing > 0:
        raise NavvizError(f"--spacing must be > 0 metres, got {args.spacing}")
    xy = route_xy_from_file(args.from_file, session.manifest.georef.origin_lat_lon)
    try:
        return resample_polyline(xy, args.spacing), str(args.from_file)
    except NavvizError as exc:
        raise MapError(args.from_file, str(exc)) from None


def _set_route(session: Session, xy_m: np.ndarray, source: str, align: bool) -> None:
    from navviz.route import current_revision, read_alignment, save_alignment, session_route_points
    from navviz.route.align import AlignSettings, align_session
    from navviz.route.drawn import drawn_route_from_world, realign, route_revision, save_route
    from navviz.session.stale import mark_alignment_stale

    folder = session.folder
    route = drawn_route_from_world(xy_m, session.manifest.georef, session.map_image.shape[:2], source)
    saved = read_alignment(folder) if (folder / L.ALIGNMENT).is_file() else None
    settings = saved[0].settings if saved else AlignSettings()
    old_route = session_route_points(session, settings)
    new_rev = save_route(folder, route, route_revision(folder), source)
    print(f"{folder / L.ROUTE}: {len(route.points_px)} points, {len(route.heading_labels)} heading labels, "
          f"revision {new_rev} (from {source})")
    if not align:
        if mark_alignment_stale(folder, f"route replaced by {Path(source).name if Path(source).exists() else source}"):
            print("  the saved alignment is now marked stale (navviz align, or --align, re-solves it)")
        return
    if saved:
        r = realign(folder, saved[0].pins, old_route, settings)
        al, kept, dropped = r.alignment, r.kept, r.dropped
    else:
        al, kept, dropped = align_session(Session.open(folder), (), settings), (), ()
    rev = save_alignment(folder, al, expected_revision=current_revision(folder))
    print(f"  re-aligned: {al.num_frames} frames, DTW cost {al.cost_m:.1f} m, alignment revision {rev}; "
          f"pins kept {len(kept)}, dropped {len(dropped)}"
          + "".join(f"\n  dropped pin {p.frame}:{p.route_index} ({p.kind})" for p in dropped))


def run_route(args: argparse.Namespace) -> int:
    session = Session.open(args.session)
    if args.from_file is None and not args.from_trajectory and args.to is None:
        raise NavvizError("give --from FILE, --from-trajectory or --to FILE")
    if args.to is not None and args.to.suffix.lower() not in (".gpx", ".geojson", ".json"):
        raise MapError(args.to, "route export: expected a .gpx or .geojson file name")
    if args.from_file is not None or args.from_trajectory:
        xy, source = _route_xy(session, args)
        _set_route(session, xy, source, args.align)
    if args.to is not None:
        from navviz.maps.geodesy import enu_to_lat_lon
        from navviz.maps.routeio import write_route_file

        s = Session.open(session.folder)
        xy = s.manifest.georef.px_to_world(s.route.points_px)
        out = write_route_file(args.to, enu_to_lat_lon(xy, s.manifest.georef.origin_lat_lon), s.name)
        print(f"{out}: {len(xy)} route points")
    return 0
