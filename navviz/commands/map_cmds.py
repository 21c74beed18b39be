"""``navviz map``: give a session a plan-view map (here: rendered from OpenStreetMap data)."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from navviz.maps.render import STYLES


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("map", help="give a session a plan-view map rendered from OpenStreetMap data",
                       description="Render the plan-view map around the drive from an OpenStreetMap file "
                       "(.osm XML or .osm.pbf, read with pyosmium) in a web-map style, georeferenced in the "
                       "session's local ENU frame; writes map/map.png, the georef in the manifest and the road "
                       "graph map/roadgraph.json (junctions for fake instructions). The drawn route is kept "
                       "(re-expressed in the new map's pixels).")
    p.add_argument("session", help="session folder")
    p.add_argument("--osm", required=True, metavar="FILE.osm", help="OpenStreetMap file (.osm or .osm.pbf)")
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

    session = Session.open(args.session)
    osm = read_osm(Path(args.osm))
    origin = session.manifest.georef.origin_lat_lon
    drive = np.asarray(session.poses_xyz_yaw[:, :2])
    m = osm_map(osm, lambda ll: lat_lon_to_enu(ll, origin), drive, args.px_per_m, args.margin, args.style)
    out = install_map(session.folder, m.image, m.world_from_map_px, m.graph, osm.path)
    h, w = m.image.shape[:2]
    print(f"{out}: {w} x {h} px at {args.px_per_m:g} px/m from {osm.path.name} ({len(osm.ways)} ways); "
          f"road graph: {len(m.graph.edges)} roads, {len(m.graph.junctions)} junctions")
    return 0
