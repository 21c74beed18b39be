"""``navviz map``: give a session a plan-view map, rendered from OpenStreetMap data (``--osm``) or
an image placed with its world file (``--map FILE.png --map-world FILE.pgw --map-crs CRS``)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from navviz.commands.import_cmds import add_map_args, map_spec_of
from navviz.errors import NavvizError
from navviz.maps.render import STYLES


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("map", help="give a session a plan-view map rendered from OpenStreetMap data",
                       description="Render the plan-view map around the drive from an OpenStreetMap file "
                       "(.osm XML or .osm.pbf, read with pyosmium) in a web-map style, georeferenced in the "
                       "session's local ENU frame; writes map/map.png, the georef in the manifest and the road "
                       "graph map/roadgraph.json (junctions for fake instructions). The drawn route is kept "
                       "(re-expressed in the new map's pixels). Or place an image of your own: --map FILE.png "
                       "--map-world FILE.pgw --map-crs CRS (an ESRI world file in any CRS pyproj reads). A saved "
                       "alignment is marked stale (navviz info and the web tool say so; navviz align re-solves).")
    p.add_argument("session", help="session folder")
    p.add_argument("--osm", default=None, metavar="FILE.osm", help="OpenStreetMap file (.osm or .osm.pbf)")
    add_map_args(p)
    p.add_argument("--style", choices=STYLES, default="web", help="web (default): web-map colours; plain: grey roads")
    p.add_argument("--px-per-m", type=float, default=2.0, metavar="K", help="map pixels per metre (default 2)")
    p.add_argument("--margin", type=float, default=60.0, metavar="M", help="map extent beyond the drive (60 m)")
    p.set_defaults(func=run_map)


def run_map(args: argparse.Namespace) -> int:
    from navviz.maps.install import install_map
    from navviz.maps.osm import read_osm
    from navviz.maps.osmmap import osm_map
    from navviz.session import Session
    from navviz.sim.gps import lat_lon_to_enu

    spec = map_spec_of(args)
    if (spec is None) == (args.osm is None):
        raise NavvizError("give either --osm FILE.osm or --map FILE.png --map-world FILE.pgw --map-crs CRS")
    if spec is not None:
        return _run_world_file(args.session, spec)
    session = Session.open(args.session)
    osm = read_osm(Path(args.osm))
    origin = session.manifest.georef.origin_lat_lon
    drive = np.asarray(session.poses_xyz_yaw[:, :2])
    m = osm_map(osm, lambda ll: lat_lon_to_enu(ll, origin), drive, args.px_per_m, args.margin, args.style)
    out = install_map(session.folder, m.image, m.world_from_map_px, m.graph, osm.path)
    h, w = m.image.shape[:2]
    print(f"{out}: {w} x {h} px at {args.px_per_m:g} px/m from {osm.path.name} ({len(osm.ways)} ways); "
          f"road graph: {len(m.graph.edges)} roads, {len(m.graph.junctions)} junctions")
    _mark_stale(session.folder, f"map replaced from {osm.path.name}")
    return 0


def _mark_stale(folder: Path, reason: str) -> None:
    from navviz.session.stale import mark_alignment_stale

    if mark_alignment_stale(folder, reason):
        print("  the saved alignment is now marked stale (navviz align re-solves it)")


def _run_world_file(folder: str, spec) -> int:  # noqa: ANN001 (navviz.io.output.MapSpec)
    """Place an image with its world file in the session's local frame."""
    from navviz.maps.geodesy import LocalFrame
    from navviz.maps.install import install_map
    from navviz.maps.placement import place_world_file
    from navviz.session import Session

    session = Session.open(folder)
    rgb, georef = place_world_file(spec.image, spec.world_file, spec.crs, LocalFrame(*session.manifest.georef.origin_lat_lon))
    out = install_map(session.folder, rgb, georef.world_from_map_px, None, spec.image)
    h, w = rgb.shape[:2]
    print(f"{out}: {w} x {h} px at {georef.metres_per_px:.3f} m/px from {spec.image} ({spec.crs})")
    _mark_stale(session.folder, f"map replaced by {Path(spec.image).name} ({spec.crs})")
    return 0
