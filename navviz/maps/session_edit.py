"""Replace the map or the route of an existing session, atomically, marking the alignment stale.

The drawn route is stored in map pixels, so a new map re-expresses it through world metres
(old georef -> world -> new georef). Everything is checked before anything is written; each
file is then replaced with ``atomic_write_bytes``; the manifest's provenance records the source.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np

from navviz.errors import SessionError
from navviz.maps.geodesy import LocalFrame
from navviz.maps.placement import MapPlacementError, place_world_file
from navviz.maps.roadgraph import ROAD_GRAPH
from navviz.maps.routefile import route_from_file
from navviz.session import DrawnRoute, Manifest, Session, atomic_write_bytes
from navviz.session import layout as L
from navviz.session.stale import mark_alignment_stale


def _write_manifest(folder: Path, manifest: Manifest, key: str, source: dict) -> None:
    prov = manifest.provenance
    new = dataclasses.replace(manifest, provenance=dataclasses.replace(prov, params={**prov.params, key: source}))
    atomic_write_bytes(folder / L.MANIFEST, json.dumps(new.to_dict(), indent=1).encode())


def set_map_from_world_file(folder: Path | str, image: Path, world_file: Path, crs: str) -> tuple[Path, bool]:
    """Place ``image`` with its world file in the session; returns (map path, alignment marked stale)."""
    session = Session.open(folder)
    frame = LocalFrame(*session.manifest.georef.origin_lat_lon)
    rgb, georef = place_world_file(image, world_file, crs, frame)
    h, w = rgb.shape[:2]
    px = georef.world_to_px(np.asarray(session.poses_xyz_yaw[:, :2]))
    inside = (px[:, 0] >= 0) & (px[:, 0] < w) & (px[:, 1] >= 0) & (px[:, 1] < h)
    if not inside.any():
        raise MapPlacementError(world_file, f"the map does not cover the drive (none of its {len(px)} poses falls on "
                                f"the {w}x{h} image): check --map-crs and the world file")
    old = session.manifest.georef
    route = DrawnRoute(georef.world_to_px(old.px_to_world(session.route.points_px)), session.route.heading_labels)
    ok, png = cv2.imencode(".png", np.ascontiguousarray(rgb[:, :, ::-1]))
    if not ok:
        raise SessionError(session.folder / L.MAP_IMAGE, "could not encode the map as PNG")
    atomic_write_bytes(session.folder / L.MAP_IMAGE, png.tobytes())
    (session.folder / ROAD_GRAPH).unlink(missing_ok=True)  # an OSM map's road graph does not describe this image
    atomic_write_bytes(session.folder / L.ROUTE, route.to_json().encode())
    _write_manifest(session.folder, dataclasses.replace(session.manifest, georef=georef), "map",
                    {"image": str(image), "world_file": str(world_file), "crs": crs})
    stale = mark_alignment_stale(session.folder, f"map replaced by {Path(image).name} ({crs})")
    return session.folder / L.MAP_IMAGE, stale


def set_route_from_file(folder: Path | str, route_file: Path, spacing_m: float = 5.0) -> tuple[DrawnRoute, bool]:
    """Replace the drawn route by a GPX / GeoJSON file; returns (route, alignment marked stale)."""
    session = Session.open(folder)
    georef = session.manifest.georef
    route = route_from_file(route_file, LocalFrame(*georef.origin_lat_lon), georef, spacing_m)
    atomic_write_bytes(session.folder / L.ROUTE, route.to_json().encode())
    _write_manifest(session.folder, session.manifest, "route", {"file": str(route_file)})
    stale = mark_alignment_stale(session.folder, f"route replaced by {Path(route_file).name}")
    return route, stale
