"""Put a new plan-view map into a session: image, georeference, road graph, route re-expressed.

The drawn route is stored in map pixels, so a new map re-expresses it through world metres
(old georef -> world -> new georef); the alignment is in world metres and stays valid. All
checks run before anything is written; each file is then replaced atomically.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import cv2
import numpy as np

from navviz.errors import SessionError
from navviz.maps.osm import MapError
from navviz.maps.roadgraph import ROAD_GRAPH, RoadGraph
from navviz.session import DrawnRoute, Georef, Session, atomic_write_bytes
from navviz.session import layout as L
from navviz.session.stale import mark_alignment_stale


def route_in_new_map(route: DrawnRoute, old: Georef, new: Georef) -> DrawnRoute:
    """The same route (world metres unchanged) in the pixels of the map with georef ``new``."""
    return DrawnRoute(new.world_to_px(old.px_to_world(route.points_px)), route.heading_labels)


def install_map(folder: Path | str, map_rgb: np.ndarray, world_from_map_px: np.ndarray,
                graph: RoadGraph | None, source: Path | str) -> tuple[Path, bool]:
    """Write ``map_rgb (H, W, 3) uint8`` as the session's map; returns the map path and
    whether a saved alignment was marked stale (as ``navviz map --map`` does).

    Raises MapError (naming ``source``) when the session's route would lie outside the new map.
    A previous road graph is removed when ``graph`` is None (a raster map has none).
    """
    folder = Path(folder)
    session = Session.open(folder)
    old = session.manifest.georef
    new = Georef(np.asarray(world_from_map_px, np.float64), old.origin_lat_lon)
    h, w = map_rgb.shape[:2]
    route = None
    if (folder / L.ROUTE).is_file():
        route = route_in_new_map(session.route, old, new)
        px = route.points_px
        if np.any(px < 0) or np.any(px[:, 0] > w) or np.any(px[:, 1] > h):
            raise MapError(source, "the session's route lies outside the new map")
    ok, png = cv2.imencode(".png", np.ascontiguousarray(map_rgb[:, :, ::-1]))
    if not ok:
        raise SessionError(folder / L.MAP_IMAGE, "could not encode the map as PNG")
    manifest = dataclasses.replace(session.manifest, georef=new)
    atomic_write_bytes(folder / L.MAP_IMAGE, png.tobytes())
    if graph is not None:
        atomic_write_bytes(folder / ROAD_GRAPH, json.dumps(graph.to_dict()).encode())
    else:
        (folder / ROAD_GRAPH).unlink(missing_ok=True)
    if route is not None:
        atomic_write_bytes(folder / L.ROUTE, route.to_json().encode())
    atomic_write_bytes(folder / L.MANIFEST, json.dumps(manifest.to_dict(), indent=1).encode())
    stale = mark_alignment_stale(folder, f"map replaced by {Path(source).name} (OpenStreetMap)")
    return folder / L.MAP_IMAGE, stale
