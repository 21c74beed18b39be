"""The simulator's world as OpenStreetMap data (``navviz simulate --osm-out FILE.osm``).

Every road edge becomes a ``highway=residential`` way (``width`` = its asphalt, 2 lanes, or
``oneway=yes`` in its driving direction) whose end nodes are the junction nodes shared with
the other edges, the sidewalks ``highway=footway`` ways beside it, every building a closed ``building=yes`` way, and the
campus lawn one ``landuse=grass`` area. So the OSM path (``navviz map --osm``) can be tested
on a world whose truth is known.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from navviz.maps.osm import NewWay, write_osm
from navviz.session import classes as C
from navviz.sim.paths import offset_right
from navviz.sim.roads import CURB_M, SIDEWALK_M
from navviz.sim.world import MARGIN_M, World

ToLatLon = Callable[[np.ndarray], np.ndarray]


class _Ids:
    """Node ids handed out in order, with their (lat, lon)."""

    def __init__(self, to_lat_lon: ToLatLon) -> None:
        self.to_lat_lon, self.next = to_lat_lon, 1
        self.lat_lon: dict[int, tuple[float, float]] = {}

    def add(self, xy_m: np.ndarray) -> list[int]:
        ll = self.to_lat_lon(np.asarray(xy_m, np.float64).reshape(-1, 2))
        ids = list(range(self.next, self.next + len(ll)))
        self.lat_lon.update({i: (float(a), float(b)) for i, (a, b) in zip(ids, ll)})
        self.next += len(ll)
        return ids


def world_ways(world: World, to_lat_lon: ToLatLon) -> tuple[dict[int, tuple[float, float]], list[NewWay]]:
    """Nodes (id -> lat, lon) and ways of the world (see the module doc)."""
    ids = _Ids(to_lat_lon)
    g = world.graph
    junction_id = dict(zip(g.nodes, ids.add(np.array([g.nodes[n] for n in g.nodes]))))
    ways: list[NewWay] = []
    for (a, b), line in g.edges.items():
        half = g.profile((a, b)).half_m
        road = {"highway": "residential", "width": f"{2 * half:g}", "lanes": "2"}
        inner = ids.add(line[1:-1]) if len(line) > 2 else []
        order = [junction_id[a], *inner, junction_id[b]]
        if (a, b) in g.oneway or (b, a) in g.oneway:
            road = {**road, "oneway": "yes", "lanes": "1"}
            order = order if (a, b) in g.oneway else order[::-1]
        ways.append(NewWay(order, road))
        walk_m = half + CURB_M + SIDEWALK_M / 2
        for side in (-walk_m, walk_m):
            walk = offset_right(line, side)[::2]
            ways.append(NewWay(ids.add(walk), {"highway": "footway", "width": f"{SIDEWALK_M:g}"}))
    boxes = world.static
    for corners in boxes.corners_xy()[boxes.cls == C.BUILDING]:
        ring = ids.add(corners)
        ways.append(NewWay([*ring, ring[0]], {"building": "yes"}))
    xa, ya, xb, yb = g.bounds_m(MARGIN_M)
    lawn = ids.add(np.array([[xa, ya], [xb, ya], [xb, yb], [xa, yb]]))
    ways.append(NewWay([*lawn, lawn[0]], {"landuse": "grass"}))
    return ids.lat_lon, ways


def write_world_osm(world: World, path: Path | str, to_lat_lon: ToLatLon) -> Path:
    """Write the world as an OSM file (XML for ``.osm``, PBF for ``.osm.pbf``)."""
    nodes, ways = world_ways(world, to_lat_lon)
    return write_osm(path, nodes, ways)
