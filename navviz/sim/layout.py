"""World layouts: which road network a world seed draws.

``grid-v1`` (the default, what the shipped weights were trained on): the legacy jittered
4 x 3 grid of ``navviz.sim.roads.build_road_graph``, the same topology in every seed.

``proc-v1``: a procedural network over more than 1 km^2 that the seed draws whole: an
irregular lattice (random block sizes, sheared and turned, so roads meet at angles),
lattice roads removed (T-junctions), slanted connectors that meet the lattice at acute
angles (Y-like forks), cul-de-sacs (dead ends), bowed roads (curves), one or two
roundabouts (one-way rings, driven counter-clockwise) and roads of three widths (narrow
without parking, standard, wide avenues). Every junction is checked so that each way out
is a distinct straight / left / right for every way in (a probe can name it).
"""

from __future__ import annotations

from collections import deque

import numpy as np

from navviz.sim.config import LAYOUTS
from navviz.sim.roads import Node, RoadGraph, RoadProfile

DEFAULT_LAYOUT = "grid-v1"

# Disjoint world seeds of the procedural layout: training, validation (decisions), test (the report only).
TRAIN_WORLDS = tuple(range(1000, 1012))
VAL_WORLDS = (2000, 2001, 2002)
TEST_WORLDS = (3000, 3001, 3002)

N_COLS, N_ROWS = 6, 6  # lattice nodes
SPACING_M = (155.0, 215.0)  # block side range
HALF_WIDTHS_M = (4.5, 5.5, 7.0)  # narrow, standard, wide asphalt half widths
HALF_WIDTH_P = (0.25, 0.55, 0.20)
RING_HALF_M = 5.0
SPUR_HALF_M = 4.5


def _polyline(p0: np.ndarray, p1: np.ndarray, bow_m: float) -> np.ndarray:
    """Road p0 -> p1 sampled every ~1 m, bowed sideways by ``bow_m`` (sine, left +)."""
    length = float(np.linalg.norm(p1 - p0))
    t = np.linspace(0.0, 1.0, max(int(length), 2) + 1)
    d = (p1 - p0) / length
    left = np.array([-d[1], d[0]])
    return p0 + np.outer(t, p1 - p0) + np.outer(bow_m * np.sin(np.pi * t), left)


def _arc(centre: np.ndarray, r: float, a0: float, a1: float) -> np.ndarray:
    """Counter-clockwise arc from angle a0 to a1 (radians), about every metre."""
    a1 = a0 + (a1 - a0) % (2 * np.pi)
    n = max(int(r * (a1 - a0)), 2) + 1
    a = np.linspace(a0, a1, n)
    return centre + r * np.stack([np.cos(a), np.sin(a)], 1)


def _key(a: Node, b: Node) -> tuple[Node, Node]:
    return (a, b) if a < b else (b, a)


def _connected(nodes: set[Node], edges: set[tuple[Node, Node]]) -> bool:
    adj: dict[Node, list[Node]] = {n: [] for n in nodes}
    for a, b in edges:
        adj[a].append(b)
        adj[b].append(a)
    start = next(iter(nodes))
    seen, todo = {start}, deque([start])
    while todo:
        for nb in adj[todo.popleft()]:
            if nb not in seen:
                seen.add(nb)
                todo.append(nb)
    return len(seen) == len(nodes)


def _lattice(rng: np.random.Generator) -> dict[Node, np.ndarray]:
    """Irregular lattice: random column / row spacings, shear, rotation and node jitter."""
    xs = np.concatenate([[0.0], np.cumsum(rng.uniform(*SPACING_M, N_COLS - 1))])
    ys = np.concatenate([[0.0], np.cumsum(rng.uniform(*SPACING_M, N_ROWS - 1))])
    shear, angle = rng.uniform(-0.3, 0.3), rng.uniform(-0.4, 0.4)
    c, s = np.cos(angle), np.sin(angle)
    nodes = {}
    for i in range(N_COLS):
        for j in range(N_ROWS):
            p = np.array([xs[i] + shear * ys[j], ys[j]]) + rng.uniform(-15.0, 15.0, 2)
            nodes[(i, j)] = np.array([c * p[0] - s * p[1], s * p[0] + c * p[1]])
    return nodes


def _topology(rng: np.random.Generator, nodes: dict[Node, np.ndarray]) -> set[tuple[Node, Node]]:
    """Lattice roads, about 15 % removed where the network stays connected and no node drops below 2."""
    edges = {_key((i, j), (i + di, j + dj)) for (i, j) in nodes for di, dj in ((1, 0), (0, 1))
             if (i + di, j + dj) in nodes}
    order = sorted(edges)
    rng.shuffle(order)
    removed = 0
    for e in order:
        if removed >= int(0.15 * len(order)):
            break
        rest = edges - {e}
        deg = {n: sum(n in k for k in rest) for n in e}
        if min(deg.values()) >= 2 and _connected(set(nodes), rest):
            edges, removed = rest, removed + 1
    return edges


def _add_connectors(rng, nodes, edges, polylines, count: int) -> None:
    """Slanted roads across a block, from one lattice road's 15 % point to the opposite road's 85 % point."""
    horizontal = [e for e in sorted(edges) if e[0][1] == e[1][1]]
    rng.shuffle(horizontal)
    used: set[int] = set()
    made = 0
    for (a, b) in horizontal:
        (i, j) = a
        top = _key((i, j + 1), (i + 1, j + 1))
        if made >= count or top not in edges or j in used or (a, b) not in edges:
            continue
        for (e, t, tag) in (((a, b), 0.15, 0), (top, 0.85, 1)):
            p = nodes[e[0]] + t * (nodes[e[1]] - nodes[e[0]])
            m = (100 + made, tag)
            nodes[m] = p
            edges.discard(e)
            edges |= {_key(e[0], m), _key(m, e[1])}
        edges.add(_key((100 + made, 0), (100 + made, 1)))
        used.add(j)
        made += 1


def _add_spurs(rng, nodes, edges, count: int) -> None:
    """Cul-de-sacs: 50-80 m roads out of border nodes, along the bisector of the widest gap
    between the node's roads (so the spur is a way of its own class, not a twin of another)."""
    border = sorted(n for n in nodes if n[0] < 100 and (n[0] in (0, N_COLS - 1) or n[1] in (0, N_ROWS - 1)))
    for k, n in enumerate(rng.permutation(len(border))[:count]):
        b = border[int(n)]
        ang = sorted(float(np.arctan2(*(nodes[m] - nodes[b])[::-1])) for e in edges if b in e
                     for m in e if m != b)
        gaps = np.diff(ang + [ang[0] + 2 * np.pi])
        k_gap = int(np.argmax(gaps))
        a = ang[k_gap] + 0.5 * gaps[k_gap] + rng.uniform(-0.15, 0.15)
        end = (200 + k, 0)
        nodes[end] = nodes[b] + rng.uniform(50.0, 80.0) * np.array([np.cos(a), np.sin(a)])
        edges.add(_key(b, end))


def _add_roundabouts(rng, nodes, edges, polylines, oneway, count: int) -> list[tuple[Node, Node]]:
    """Replace ``count`` interior crossroads by rings (one-way, counter-clockwise); returns the ring edges."""
    def lattice_only(n: Node) -> bool:  # no connector node on its roads (the ring would cut into them)
        return all(m[0] < 100 for e in edges if n in e for m in e)

    inner = [n for n in sorted(nodes) if n[0] < 100 and 0 < n[0] < N_COLS - 1 and 0 < n[1] < N_ROWS - 1
             and sum(n in e for e in edges) == 4 and lattice_only(n)]
    rng.shuffle(inner)
    ring_edges: list[tuple[Node, Node]] = []
    chosen: list[Node] = []
    for n in inner:
        if len(chosen) >= count:
            break
        if any(abs(n[0] - m[0]) + abs(n[1] - m[1]) < 3 for m in chosen):
            continue
        chosen.append(n)
        arms = sorted(b if a == n else a for a, b in edges if n in (a, b))
        ang = {m: float(np.arctan2(*(nodes[m] - nodes[n])[::-1])) for m in arms}
        arms.sort(key=lambda m: ang[m])
        gaps = np.diff([ang[m] for m in arms] + [ang[arms[0]] + 2 * np.pi])
        r = float(np.clip(30.0 / gaps.min(), 20.0, 32.0))
        ring = [(300 + len(chosen), k) for k in range(len(arms))]
        for m, rn in zip(arms, ring):
            nodes[rn] = nodes[n] + r * np.array([np.cos(ang[m]), np.sin(ang[m])])
            edges.discard(_key(n, m))
            edges.add(_key(rn, m))
        for k, rn in enumerate(ring):
            nxt = ring[(k + 1) % len(ring)]
            arc = _arc(nodes[n], r, ang[arms[k]], ang[arms[(k + 1) % len(arms)]])
            key = _key(rn, nxt)
            polylines[key] = arc if key == (rn, nxt) else arc[::-1].copy()
            oneway.add((rn, nxt))
            edges.add(key)
            ring_edges.append(key)
        del nodes[n]
    return ring_edges


def _distinct_ways(graph: RoadGraph) -> list[Node]:
    """Nodes where two ways out fall in the same straight / left / right class for some way in."""
    from navviz.sim.paths import junction_options

    bad = []
    for n in graph.nodes:
        nbs = graph.neighbours(n)
        for prev in nbs:
            if not graph.allowed(prev, n):
                continue
            ways = [m for m in nbs if m != prev and graph.allowed(n, m)]
            if len(junction_options(graph, prev, n)) < len(ways):
                bad.append(n)
                break
    return bad


def build_procedural_graph(seed: int) -> RoadGraph:
    """The ``proc-v1`` road network of world ``seed`` (see the module docstring)."""
    rng = np.random.default_rng([seed, 201])
    nodes = _lattice(rng)
    edges = _topology(rng, nodes)
    polylines: dict[tuple[Node, Node], np.ndarray] = {}
    oneway: set[tuple[Node, Node]] = set()
    _add_connectors(rng, nodes, edges, polylines, int(rng.integers(2, 4)))
    _add_spurs(rng, nodes, edges, int(rng.integers(2, 4)))
    ring = set(_add_roundabouts(rng, nodes, edges, polylines, oneway, int(rng.integers(1, 3))))
    profiles: dict[tuple[Node, Node], RoadProfile] = {}
    bows: dict[tuple[Node, Node], float] = {}
    for e in sorted(edges):
        if e in ring:
            profiles[e] = RoadProfile.of_half_width(RING_HALF_M)
            continue
        spur = e[0][0] >= 200 or e[1][0] >= 200
        half = SPUR_HALF_M if spur else float(rng.choice(HALF_WIDTHS_M, p=HALF_WIDTH_P))
        if half != 5.5:
            profiles[e] = RoadProfile.of_half_width(half)
        length = float(np.linalg.norm(nodes[e[1]] - nodes[e[0]]))
        if not spur and e[0][0] < 100 and e[1][0] < 100 and rng.random() < 0.35:
            bows[e] = float(rng.choice([-1.0, 1.0]) * rng.uniform(0.05, 0.12) * length)
    for attempt in range(6):  # straighten the roads (then drop the spurs) at junctions whose ways look alike
        for e in edges - ring:
            polylines[e] = _polyline(nodes[e[0]], nodes[e[1]], bows.get(e, 0.0))
        graph = RoadGraph(dict(sorted(nodes.items())), dict(sorted(polylines.items())), profiles, frozenset(oneway),
                          "proc-v1")
        bad = set(_distinct_ways(graph))
        if not bad:
            break
        bows = {e: b for e, b in bows.items() if not (set(e) & bad)}
        if attempt >= 3:
            for e in [e for e in edges if set(e) & bad and max(e[0][0], e[1][0]) >= 200]:
                edges.discard(e)
                polylines.pop(e, None)
                nodes.pop(e[0] if e[0][0] >= 200 else e[1])
    return graph


__all__ = ["DEFAULT_LAYOUT", "LAYOUTS", "TEST_WORLDS", "TRAIN_WORLDS", "VAL_WORLDS", "build_procedural_graph"]
