"""The campus road network: junctions joined by roads, as a graph of centre polylines.

Nodes are keyed by ``(i, j)`` integer pairs; every edge carries a centre polyline in world
metres sampled about every metre. ``build_road_graph`` is the legacy layout ``grid-v1``
(the one the shipped weights were trained on): a jittered 4 x 3 grid, interior nodes
crossroads, border nodes T-junctions, corner nodes bends, two edges bowed into curves.
The procedural layout ``proc-v1`` lives in ``navviz.sim.layout``; it adds per-road
cross-sections (``RoadProfile``) and one-way roads (roundabout rings).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

Node = tuple[int, int]

# Cross-section of every road, metres from the centre line (right-hand traffic).
LANE_OFFSET_M = 1.75  # lane centre, each side
EDGE_LINE_M = 3.6  # solid edge line; the strip outside it is for parked cars and cyclists
PARKING_OFFSET_M = 4.55  # centre of a parked car
ROAD_HALF_M = 5.5  # asphalt ends here, the curb starts
CURB_M = 0.3
SIDEWALK_M = 2.5

GRID_COLS, GRID_ROWS = 4, 3
BOWED_EDGES: dict[tuple[Node, Node], float] = {((0, 0), (1, 0)): -9.0, ((3, 1), (3, 2)): 16.0}


@dataclass(frozen=True)
class RoadProfile:
    """Cross-section of one road, metres from its centre line (right-hand traffic)."""

    half_m: float = ROAD_HALF_M  # asphalt ends here, the curb starts
    edge_line_m: float = EDGE_LINE_M  # solid edge line
    parking_m: float | None = PARKING_OFFSET_M  # centre of a parked car (None: no parking strip)

    @classmethod
    def of_half_width(cls, half_m: float) -> RoadProfile:
        """A road of asphalt half width ``half_m``: parking strips from 5.5 m on, else a 0.9 m shoulder."""
        if half_m >= ROAD_HALF_M:
            return cls(half_m, half_m - (ROAD_HALF_M - EDGE_LINE_M), half_m - (ROAD_HALF_M - PARKING_OFFSET_M))
        return cls(half_m, half_m - 0.9, None)


LEGACY_PROFILE = RoadProfile()


@dataclass(frozen=True)
class RoadGraph:
    """Junction positions ``nodes[(i, j)] -> (2,) float64`` and edges ``(a, b) -> (n, 2)``
    centre polylines from a to b (canonical order a < b; reverse it to drive b -> a).
    ``profiles``: cross-sections of the roads that differ from ``LEGACY_PROFILE``;
    ``oneway``: (from, to) of roads driven only that way (the other direction is refused)."""

    nodes: dict[Node, np.ndarray]
    edges: dict[tuple[Node, Node], np.ndarray]
    profiles: dict[tuple[Node, Node], RoadProfile] = field(default_factory=dict)
    oneway: frozenset[tuple[Node, Node]] = frozenset()
    layout: str = "grid-v1"

    def profile(self, edge: tuple[Node, Node]) -> RoadProfile:
        """The cross-section of the road ``edge`` (canonical key)."""
        return self.profiles.get(edge, LEGACY_PROFILE)

    def allowed(self, a: Node, b: Node) -> bool:
        """May a vehicle drive the road from ``a`` to ``b``?"""
        return (b, a) not in self.oneway

    def neighbours(self, n: Node) -> list[Node]:
        return sorted({b for a, b in self.edges if a == n} | {a for a, b in self.edges if b == n})

    def degree(self, n: Node) -> int:
        return len(self.neighbours(n))

    def centre_line(self, a: Node, b: Node) -> np.ndarray:
        """(n, 2) centre polyline driven from node a to node b."""
        if (a, b) in self.edges:
            return self.edges[(a, b)]
        if (b, a) in self.edges:
            return self.edges[(b, a)][::-1].copy()
        raise KeyError(f"no road between {a} and {b}")

    def bounds_m(self, margin_m: float) -> tuple[float, float, float, float]:
        """(x_min, y_min, x_max, y_max) of all roads plus ``margin_m``."""
        pts = np.concatenate(list(self.edges.values()))
        lo, hi = pts.min(0) - margin_m, pts.max(0) + margin_m
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def _edge_polyline(p0: np.ndarray, p1: np.ndarray, bow_m: float) -> np.ndarray:
    """Straight road p0 -> p1, sampled every ~1 m, bowed sideways by ``bow_m`` (sine, left +)."""
    length = float(np.linalg.norm(p1 - p0))
    t = np.linspace(0.0, 1.0, max(int(length), 2) + 1)
    d = (p1 - p0) / length
    left = np.array([-d[1], d[0]])
    return p0 + np.outer(t, p1 - p0) + np.outer(bow_m * np.sin(np.pi * t), left)


def build_road_graph(seed: int, block_x_m: float = 110.0, block_y_m: float = 100.0, jitter_m: float = 6.0) -> RoadGraph:
    """The grid network of ``GRID_COLS x GRID_ROWS`` junctions, positions jittered by the seed."""
    rng = np.random.default_rng([seed, 1])
    nodes: dict[Node, np.ndarray] = {}
    for i in range(GRID_COLS):
        for j in range(GRID_ROWS):
            nodes[(i, j)] = np.array([i * block_x_m, j * block_y_m]) + rng.uniform(-jitter_m, jitter_m, 2)
    edges: dict[tuple[Node, Node], np.ndarray] = {}
    for i in range(GRID_COLS):
        for j in range(GRID_ROWS):
            for a, b in (((i, j), (i + 1, j)), ((i, j), (i, j + 1))):
                if b in nodes:
                    edges[(a, b)] = _edge_polyline(nodes[a], nodes[b], BOWED_EDGES.get((a, b), 0.0))
    return RoadGraph(nodes, edges)
