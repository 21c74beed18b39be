"""A session's plan-view map from OpenStreetMap: the image, its georeference and road graph.

``osm_map(osm, project, drive_xy_m)`` renders the ways around the drive (its bounding box
plus ``margin_m``) and builds the road graph of the same ways; it refuses a map with no road
near the drive (a wrong file or a wrong place), since every later stage needs one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.maps.osm import MapError, OsmData
from navviz.maps.render import MapCanvas, Project, Style, render_map, road_width_m
from navviz.maps.roadgraph import RoadGraph, RoadLine, build_road_graph

MAX_PIXELS = 80_000_000  # a map larger than this (about 9000 x 9000) is refused, not allocated


@dataclass(frozen=True)
class OsmMap:
    """``image (H, W, 3) uint8`` RGB, ``world_from_map_px (2, 3)`` and the road graph (world metres)."""

    image: np.ndarray
    world_from_map_px: np.ndarray
    graph: RoadGraph


def road_lines(osm: OsmData, project: Project) -> list[RoadLine]:
    """The road ways of ``osm`` (those with a car width) as graph input, projected to metres."""
    out = []
    for w in osm.ways:
        width = road_width_m(w.tags)
        if width is not None:
            out.append(RoadLine(w.node_ids, project(w.lat_lon), width))
    return out


def osm_map(osm: OsmData, project: Project, drive_xy_m: np.ndarray, px_per_m: float = 2.0,
            margin_m: float = 60.0, style: Style = "web", max_road_gap_m: float = 25.0) -> OsmMap:
    """The map around ``drive_xy_m (N, 2)``; raises MapError when no road lies within
    ``max_road_gap_m`` of most of the drive, or the map would be absurdly large."""
    if not 0.1 <= px_per_m <= 20:
        raise MapError(osm.path, f"--px-per-m must be in 0.1..20, got {px_per_m}")
    drive = np.asarray(drive_xy_m, np.float64).reshape(-1, 2)
    lo, hi = drive.min(0) - margin_m, drive.max(0) + margin_m
    canvas = MapCanvas.around(lo, hi, px_per_m)
    if canvas.width_px * canvas.height_px > MAX_PIXELS:
        raise MapError(osm.path, f"the drive spans {hi - lo} m: a {canvas.width_px} x {canvas.height_px} px map "
                       "is too large; lower --px-per-m")
    graph = build_road_graph(road_lines(osm, project))
    if not graph.edges:
        raise MapError(osm.path, "no roads (ways with a highway tag for cars) in the file")
    sample = drive[:: max(1, len(drive) // 200)]
    _, gap = graph.nearest_on_roads(sample)
    if np.median(gap) > max_road_gap_m:
        raise MapError(osm.path, f"no roads near the drive: the median distance from the drive to a road is "
                       f"{np.median(gap):.0f} m (wrong file, or wrong origin?)")
    return OsmMap(render_map(osm, project, canvas, style), canvas.world_from_map_px, graph)
