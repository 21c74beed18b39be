"""The static campus: a top-down ground class raster and oriented boxes for everything solid.

The raster (``ground_class[row, col]``, row = (y - y0) / res, north up in memory) holds
ROAD, LANE_MARKING, CURB, SIDEWALK and GRASS; buildings, tree trunks and crowns, poles and
parked cars are ``Boxes``. Everything is deterministic from the world seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from navviz.errors import NavvizError
from navviz.session import classes as C
from navviz.sim.boxes import Boxes
from navviz.sim.layout import DEFAULT_LAYOUT, LAYOUTS, build_procedural_graph
from navviz.sim.objects import place_static_objects
from navviz.sim.paths import offset_right, trim
from navviz.sim.roads import CURB_M, SIDEWALK_M, RoadGraph, build_road_graph

RASTER_RES_M = 0.05
PROC_RASTER_RES_M = 0.1  # the procedural worlds cover > 1 km^2: 0.1 m keeps the raster near 130 MB
MARGIN_M = 45.0


@dataclass(frozen=True)
class World:
    """The static campus: road graph, ground raster (origin ``x0_y0`` metres, ``res_m`` per px)
    and static boxes. Ids above ``static.instance.max()`` are free for moving objects."""

    seed: int
    graph: RoadGraph
    ground_class: np.ndarray
    x0_y0: tuple[float, float]
    res_m: float
    static: Boxes

    def class_at(self, xy_m: np.ndarray) -> np.ndarray:
        """Ground class (n,) uint8 under world points ``xy_m: (n, 2)`` (GRASS outside)."""
        col = np.floor((xy_m[:, 0] - self.x0_y0[0]) / self.res_m).astype(np.int64)
        row = np.floor((xy_m[:, 1] - self.x0_y0[1]) / self.res_m).astype(np.int64)
        h, w = self.ground_class.shape
        ok = (row >= 0) & (row < h) & (col >= 0) & (col < w)
        out = np.full(len(xy_m), C.GRASS, np.uint8)
        out[ok] = self.ground_class[row[ok], col[ok]]
        return out


def _px(xy: np.ndarray, x0: float, y0: float, res: float) -> np.ndarray:
    """World metres to cv2 fixed-point (shift=4) raster coordinates; cv2 puts integers at pixel centres."""
    return np.round(((xy - [x0, y0]) / res - 0.5) * 16).astype(np.int32)


def paint_ground(graph: RoadGraph, x0: float, y0: float, shape: tuple[int, int], res: float) -> np.ndarray:
    """(H, W) uint8 class raster: sidewalk, curb and road bands along every edge, then markings."""
    g = np.full(shape, C.GRASS, np.uint8)
    lines = [(_px(e, x0, y0, res), graph.profile(key).half_m) for key, e in graph.edges.items()]
    for extra, cls in ((CURB_M + SIDEWALK_M, C.SIDEWALK), (CURB_M, C.CURB), (0.0, C.ROAD)):
        for ln, road_half in lines:
            th = int(round(2 * (road_half + extra) / res))
            cv2.polylines(g, [ln], False, int(cls), th, cv2.LINE_8, shift=4)
    marks = np.zeros(shape, np.uint8)
    th = int(round(0.2 / res)) + 1  # about 0.2-0.25 m wide lines
    for key, e in graph.edges.items():
        edge_line = graph.profile(key).edge_line_m
        for side in (-edge_line, edge_line):
            cv2.polylines(marks, [_px(offset_right(e, side), x0, y0, res)], False, 1, th, cv2.LINE_8, shift=4)
        centre = trim(e, 0.0, 0.0)
        s = 0.25 * np.arange(len(centre))
        on = (s % 6.0) < 3.0
        for k in range(0, len(centre) - 12, 24):
            if on[k]:
                cv2.polylines(marks, [_px(centre[k : k + 12], x0, y0, res)], False, 1, th, cv2.LINE_8, shift=4)
    for p in graph.nodes.values():
        c = tuple(int(v) for v in np.round((p - [x0, y0]) / res))
        cv2.circle(marks, c, int(round(9.5 / res)), 0, -1)
    g[(marks > 0) & (g == C.ROAD)] = C.LANE_MARKING
    return g


def build_world(seed: int, layout: str = DEFAULT_LAYOUT) -> World:
    """The campus of ``seed`` in ``layout`` (see ``navviz.sim.layout.LAYOUTS``): roads,
    ground raster and static objects."""
    if layout not in LAYOUTS:
        raise NavvizError(f"unknown world layout {layout!r}; choose one of {', '.join(LAYOUTS)}")
    graph = build_road_graph(seed) if layout == "grid-v1" else build_procedural_graph(seed)
    res = RASTER_RES_M if layout == "grid-v1" else PROC_RASTER_RES_M
    xa, ya, xb, yb = graph.bounds_m(MARGIN_M)
    shape = (int(np.ceil((yb - ya) / res)), int(np.ceil((xb - xa) / res)))
    ground = paint_ground(graph, xa, ya, shape, res)
    bare = World(seed, graph, ground, (xa, ya), res, Boxes.empty())
    return World(seed, graph, ground, (xa, ya), res, place_static_objects(bare, seed))
