"""The campus road network: a jittered grid of junctions joined by (mostly) straight roads.

Nodes are keyed by grid index ``(i, j)`` (column east, row north); every edge carries a
centre polyline in world metres sampled about every metre. Interior nodes are
crossroads, border nodes T-junctions, corner nodes bends; two edges are bowed into curves.
"""

from __future__ import annotations

from dataclasses import dataclass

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
class RoadGraph:
    """Junction positions ``nodes[(i, j)] -> (2,) float64`` and edges ``(a, b) -> (n, 2)``
    centre polylines from a to b (canonical order a < b; reverse it to drive b -> a)."""

    nodes: dict[Node, np.ndarray]
    edges: dict[tuple[Node, Node], np.ndarray]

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
