"""The road graph of a map: road centre lines split at shared nodes, and its junctions.

A junction is a node shared by at least three road ends (a way passing through a node
counts two ends there, one ending at it one). The graph is saved beside the map as
``map/roadgraph.json`` in world ENU metres; where it exists, fake instructions and the
compliance probes find junctions on it (``navviz.route.instruction``), and the route
editor snaps to it. Raster maps without one keep the colour rule of ``route/junctions.py``.
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from navviz.errors import SessionError
from navviz.session import atomic_write_bytes

ROAD_GRAPH = "map/roadgraph.json"
SCHEMA = "navviz.roadgraph"
SCHEMA_VERSION = 1


@dataclass(frozen=True)
class RoadEdge:
    """A road between two graph nodes: ``xy_m (n, 2)`` centre line from ``a`` to ``b``."""

    a: int
    b: int
    xy_m: np.ndarray
    width_m: float


@dataclass(frozen=True)
class RoadGraph:
    """Nodes (id -> (2,) world metres), edges and the ids of the junction nodes."""

    nodes: dict[int, np.ndarray]
    edges: tuple[RoadEdge, ...]
    junctions: tuple[int, ...]

    @property
    def junctions_xy_m(self) -> np.ndarray:
        """(J, 2) float64 junction positions."""
        return np.array([self.nodes[j] for j in self.junctions], np.float64).reshape(-1, 2)

    def arms_rad(self, node: int, reach_m: float = 8.0) -> np.ndarray:
        """(k,) world directions (ENU, CCW from x) of the roads leaving ``node``, measured
        to the centre-line point ``reach_m`` along each (or its end)."""
        out = []
        for e in self.edges:
            for end, line in ((e.a, e.xy_m), (e.b, e.xy_m[::-1])):
                if end == node and len(line) >= 2:
                    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(line, axis=0), axis=1))])
                    p = np.array([np.interp(min(reach_m, s[-1]), s, line[:, i]) for i in (0, 1)])
                    d = p - line[0]
                    out.append(float(np.arctan2(d[1], d[0])))
        return np.asarray(out, np.float64)

    def nearest_on_roads(self, xy_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For points ``(n, 2)``: the nearest centre-line points ``(n, 2)`` and distances ``(n,)``."""
        xy_m = np.asarray(xy_m, np.float64).reshape(-1, 2)
        segs = [np.stack([e.xy_m[:-1], e.xy_m[1:]], 1) for e in self.edges if len(e.xy_m) >= 2]
        if not segs:
            return xy_m.copy(), np.full(len(xy_m), np.inf)
        s = np.concatenate(segs)  # (S, 2, 2)
        a, d = s[:, 0], s[:, 1] - s[:, 0]
        dd = np.maximum((d**2).sum(1), 1e-12)
        t = np.clip(((xy_m[:, None, :] - a[None]) * d[None]).sum(2) / dd[None], 0.0, 1.0)  # (n, S)
        q = a[None] + t[..., None] * d[None]
        dist = np.linalg.norm(q - xy_m[:, None, :], axis=2)
        k = np.argmin(dist, axis=1)
        r = np.arange(len(xy_m))
        return q[r, k], dist[r, k]

    def to_dict(self) -> dict[str, Any]:
        return {"schema": SCHEMA, "schema_version": SCHEMA_VERSION,
                "nodes": {str(k): np.round(v, 3).tolist() for k, v in self.nodes.items()},
                "edges": [{"a": e.a, "b": e.b, "width_m": e.width_m, "xy_m": np.round(e.xy_m, 3).tolist()}
                          for e in self.edges],
                "junctions": list(self.junctions)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RoadGraph:
        if d.get("schema") != SCHEMA or int(d["schema_version"]) != SCHEMA_VERSION:
            raise ValueError(f"not a {SCHEMA} v{SCHEMA_VERSION} file")
        nodes = {int(k): np.asarray(v, np.float64).reshape(2) for k, v in d["nodes"].items()}
        edges = tuple(RoadEdge(int(e["a"]), int(e["b"]), np.asarray(e["xy_m"], np.float64).reshape(-1, 2),
                               float(e["width_m"])) for e in d["edges"])
        junctions = tuple(int(j) for j in d["junctions"])
        if any(e.a not in nodes or e.b not in nodes for e in edges) or any(j not in nodes for j in junctions):
            raise ValueError("an edge or junction names a node that is not in the graph")
        return cls(nodes, edges, junctions)


@dataclass(frozen=True)
class RoadLine:
    """A road way to put in the graph: node ids ``(n,)``, centre line ``xy_m (n, 2)``, width."""

    node_ids: np.ndarray
    xy_m: np.ndarray
    width_m: float


def build_road_graph(lines: Iterable[RoadLine]) -> RoadGraph:
    """Split every road line at nodes used more than once, count road ends per node,
    and keep nodes with >= 3 ends as junctions."""
    lines = list(lines)
    uses = Counter(int(n) for ln in lines for n in ln.node_ids)
    for ln in lines:  # a way's own ends are graph nodes too
        uses[int(ln.node_ids[0])] += 1
        uses[int(ln.node_ids[-1])] += 1
    nodes: dict[int, np.ndarray] = {}
    edges: list[RoadEdge] = []
    ends: Counter[int] = Counter()
    for ln in lines:
        ids = [int(n) for n in ln.node_ids]
        cut = [k for k, n in enumerate(ids) if k in (0, len(ids) - 1) or uses[n] > 1]
        for a, b in zip(cut[:-1], cut[1:]):
            if ids[a] == ids[b] and b - a < 2:
                continue
            edges.append(RoadEdge(ids[a], ids[b], np.asarray(ln.xy_m[a:b + 1], np.float64), float(ln.width_m)))
            ends[ids[a]] += 1
            ends[ids[b]] += 1
            nodes[ids[a]], nodes[ids[b]] = np.asarray(ln.xy_m[a], np.float64), np.asarray(ln.xy_m[b], np.float64)
    junctions = tuple(sorted(n for n, c in ends.items() if c >= 3))
    return RoadGraph(nodes, tuple(edges), junctions)


def save_road_graph(folder: Path | str, graph: RoadGraph) -> Path:
    """Write ``map/roadgraph.json`` of a session atomically."""
    path = Path(folder) / ROAD_GRAPH
    atomic_write_bytes(path, json.dumps(graph.to_dict()).encode())
    return path


def load_road_graph(folder: Path | str) -> RoadGraph | None:
    """The session's road graph, or None when its map has none (a raster map)."""
    path = Path(folder) / ROAD_GRAPH
    if not path.is_file():
        return None
    try:
        return RoadGraph.from_dict(json.loads(path.read_bytes()))
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, ValueError, TypeError, AttributeError) as exc:
        raise SessionError(path, f"malformed road graph ({exc!r})") from None
