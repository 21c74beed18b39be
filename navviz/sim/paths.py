"""Lane paths over the road graph: where a vehicle drives, as arc-length samples.

A route is a node sequence; its lane path runs in the right-hand lane of every edge and
joins the edges at junctions with a smooth cubic curve. Junction records note where on the
path each junction is, which ways it offers and which way the route takes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from navviz.geometry import wrap_angle
from navviz.sim.roads import LANE_OFFSET_M, Node, RoadGraph

STEP_M = 0.5  # arc-length spacing of path samples
TRIM_M = 9.0  # lane lines stop this far from a node; the junction curve joins them


@dataclass(frozen=True)
class JunctionPass:
    """A junction on a path: node, ``s_m`` of the path point closest to it, ways offered, way taken."""

    node: Node
    xy_m: tuple[float, float]
    s_m: float
    options: tuple[str, ...]
    taken: str


@dataclass(frozen=True)
class LanePath:
    """``xy_m: (n, 2)`` samples every STEP_M metres, ``s_m: (n,)`` arc length,
    ``heading_rad: (n,)`` tangent direction, ``curvature: (n,)`` 1/m (left +)."""

    xy_m: np.ndarray
    s_m: np.ndarray
    heading_rad: np.ndarray
    curvature: np.ndarray
    nodes: tuple[Node, ...]
    junctions: tuple[JunctionPass, ...]
    _heading_unwrapped: np.ndarray = field(init=False, repr=False, compare=False)  # set in __post_init__

    def __post_init__(self) -> None:
        object.__setattr__(self, "_heading_unwrapped", np.unwrap(self.heading_rad))

    @property
    def length_m(self) -> float:
        return float(self.s_m[-1])

    def at(self, s_m: np.ndarray | float) -> tuple[np.ndarray, np.ndarray]:
        """Interpolated position (..., 2) and heading (...) at arc length ``s_m`` (clamped)."""
        s = np.clip(s_m, 0.0, self.length_m) if isinstance(s_m, np.ndarray) else min(max(float(s_m), 0.0), self.length_m)
        x = np.interp(s, self.s_m, self.xy_m[:, 0])
        y = np.interp(s, self.s_m, self.xy_m[:, 1])
        h = np.interp(s, self.s_m, self._heading_unwrapped)
        return np.stack([x, y], -1), wrap_angle(h)


def resample(xy: np.ndarray, step_m: float) -> np.ndarray:
    """Polyline ``xy: (n, 2)`` resampled at equal arc-length steps (ends kept)."""
    seg = np.linalg.norm(np.diff(xy, axis=0), axis=1)
    keep = np.concatenate([[True], seg > 1e-9])
    xy, s = xy[keep], np.concatenate([[0.0], np.cumsum(seg[seg > 1e-9])])
    n = max(int(np.ceil(s[-1] / step_m)), 1)
    t = np.linspace(0.0, s[-1], n + 1)
    return np.stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])], 1)


def offset_right(xy: np.ndarray, offset_m: float) -> np.ndarray:
    """Polyline shifted ``offset_m`` to the right of its direction of travel."""
    d = np.gradient(xy, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    right = np.stack([d[:, 1], -d[:, 0]], 1)
    return xy + offset_m * right


def trim(xy: np.ndarray, start_m: float, end_m: float) -> np.ndarray:
    """Polyline with ``start_m`` cut from its start and ``end_m`` from its end."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    t = np.arange(start_m, s[-1] - end_m, 0.25)
    return np.stack([np.interp(t, s, xy[:, 0]), np.interp(t, s, xy[:, 1])], 1)


def _bezier(p0: np.ndarray, h0: np.ndarray, p1: np.ndarray, h1: np.ndarray) -> np.ndarray:
    """Cubic curve from p0 (direction h0) to p1 (direction h1), interior points only."""
    d = 0.55 * float(np.linalg.norm(p1 - p0))
    c0, c1 = p0 + d * h0, p1 - d * h1
    t = np.linspace(0.0, 1.0, 40)[1:-1, None]
    return (1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * c0 + 3 * (1 - t) * t**2 * c1 + t**3 * p1


def classify_turn(h_in: float, h_out: float) -> str:
    """'straight', 'left' or 'right' for a change of heading (radians, CCW +)."""
    d = float(wrap_angle(h_out - h_in))
    if abs(d) < np.radians(35):
        return "straight"
    return "left" if d > 0 else "right"


def _direction(xy: np.ndarray, from_start: bool, span_m: float = 12.0) -> float:
    """Heading of the first (or last) ``span_m`` of a polyline."""
    k = min(int(span_m), len(xy) - 1)
    d = xy[k] - xy[0] if from_start else xy[-1] - xy[-1 - k]
    return float(np.arctan2(d[1], d[0]))


def junction_options(graph: RoadGraph, prev: Node, node: Node) -> dict[str, Node]:
    """The ways out of ``node`` for a vehicle arriving from ``prev`` (no U-turns, no wrong way
    into a one-way road)."""
    h_in = _direction(graph.centre_line(prev, node), from_start=False)
    out: dict[str, Node] = {}
    for nb in graph.neighbours(node):
        if nb != prev and graph.allowed(node, nb):
            out[classify_turn(h_in, _direction(graph.centre_line(node, nb), from_start=True))] = nb
    return out


def _length(xy: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(xy, axis=0), axis=1)))


def lane_path(graph: RoadGraph, nodes: list[Node] | tuple[Node, ...], lane_offset_m: float = LANE_OFFSET_M) -> LanePath:
    """The lane path of a route ``nodes`` (consecutive nodes must share a road)."""
    if len(nodes) < 2:
        raise ValueError("a route needs at least two nodes")
    pieces: list[np.ndarray] = []
    node_s: list[float] = []  # arc length at the middle of each junction curve
    for k in range(len(nodes) - 1):
        lane = offset_right(graph.centre_line(nodes[k], nodes[k + 1]), lane_offset_m)
        seg = trim(lane, TRIM_M if k > 0 else 0.0, TRIM_M if k < len(nodes) - 2 else 0.0)
        if pieces:
            p0, p1 = pieces[-1][-1], seg[0]
            h0, h1 = pieces[-1][-1] - pieces[-1][-2], seg[1] - seg[0]
            curve = np.concatenate([[p0], _bezier(p0, h0 / np.linalg.norm(h0), p1, h1 / np.linalg.norm(h1)), [p1]])
            s0 = _length(np.concatenate(pieces))
            node_s.append(s0 + 0.5 * _length(curve))
            pieces.append(curve[1:-1])
        pieces.append(seg)
    xy = resample(np.concatenate(pieces), STEP_M)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    d = np.gradient(xy, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    curv = np.gradient(np.unwrap(heading)) / STEP_M
    curv = np.convolve(curv, np.ones(5) / 5, mode="same")
    return LanePath(xy, s, heading, curv, tuple(nodes), _junction_passes(graph, nodes, node_s))


def _junction_passes(graph: RoadGraph, nodes, node_s: list[float]) -> tuple[JunctionPass, ...]:
    """Junction records for the interior nodes of a route with three or more roads."""
    out = []
    for k in range(1, len(nodes) - 1):
        node = nodes[k]
        if graph.degree(node) < 3:
            continue
        opts = junction_options(graph, nodes[k - 1], node)
        taken = next(w for w, nb in opts.items() if nb == nodes[k + 1])
        p = graph.nodes[node]
        out.append(JunctionPass(node, (float(p[0]), float(p[1])), node_s[k - 1], tuple(sorted(opts)), taken))
    return tuple(out)
