"""``navviz map SESSION --map ...`` and ``navviz route SESSION --from FILE``: a map image or a drawn
route for an existing (e.g. imported) session; a saved alignment is marked stale, not reused."""

from __future__ import annotations

import argparse
from pathlib import Path

from navviz.commands.import_cmds import add_map_args, map_spec_of
from navviz.errors import NavvizError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("map", help="place a plan-view map image (PNG + world file + CRS) in a session",
                       description="Give a session a plan-view map: an image with its ESRI world file (.pgw) in "
                       "any CRS pyproj reads, placed in the session's local ENU frame. The drawn route keeps its "
                       "world position (re-expressed in the new map's pixels); a saved alignment is marked stale.")
    p.add_argument("session", help="session folder")
    add_map_args(p)
    p.set_defaults(func=run_map)
    r = sub.add_parser("route", help="set a session's drawn route from a GPX or GeoJSON file",
                       description="Replace the session's drawn route by a GPX track/route or a GeoJSON "
                       "LineString, discretised every --spacing metres, with heading labels on its near-straight "
                       "runs. A saved alignment is marked stale (navviz info and the web tool say so; "
                       "navviz align re-solves it).")
    r.add_argument("session", help="session folder")
    r.add_argument("--from", dest="from_file", type=Path, required=True, metavar="FILE",
                   help="route file: .gpx or .geojson")
    r.add_argument("--spacing", type=float, default=5.0, metavar="M", help="vertex spacing, metres (default 5)")
    r.set_defaults(func=run_route)


def run_map(args: argparse.Namespace) -> int:
    from navviz.maps.session_edit import set_map_from_world_file

    spec = map_spec_of(args)
    if spec is None:
        raise NavvizError("give --map FILE.png --map-world FILE.pgw --map-crs CRS")
    out, stale = set_map_from_world_file(args.session, spec.image, spec.world_file, spec.crs)
    print(f"{out}: placed from {spec.image} ({spec.crs})" + ("; the saved alignment is now marked stale" if stale else ""))
    return 0


def run_route(args: argparse.Namespace) -> int:
    from navviz.maps.session_edit import set_route_from_file

    if not args.spacing > 0:
        raise NavvizError(f"--spacing must be > 0 metres, got {args.spacing}")
    route, stale = set_route_from_file(args.session, args.from_file, args.spacing)
    print(f"{args.session}: route from {args.from_file}: {len(route.points_px)} points, "
          f"{len(route.heading_labels)} heading labels" + ("; the saved alignment is now marked stale" if stale else ""))
    return 0
