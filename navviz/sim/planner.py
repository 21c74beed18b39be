"""Named routes planned on a world's own road graph, so every route works in every world.

A planned route starts on a long road, and at every junction chooses a way out (never a
U-turn, never the wrong way round a roundabout, never into a dead end, a road already
driven only when nothing else is left) until it has made the requested number of
*decisions* (junctions offering two or more ways). Choices favour the turn class
(straight / left / right) used least so far, so a tour sees all three. The plan depends
on the world seed, the route name and the number of decisions only: ``--route test``
is the same drive plan for every drive seed of a world.

The legacy grid (``grid-v1``) keeps its hand-written routes (``navviz.sim.routes``) for
the names it has; ``tour`` is planned there too.
"""

from __future__ import annotations

import zlib

import numpy as np

from navviz.errors import NavvizError
from navviz.sim.paths import junction_options
from navviz.sim.roads import Node, RoadGraph
from navviz.sim.routes import ROUTES, RouteSpec

# decisions of each planned name (tour: the ``decisions`` the caller asks for)
PLANNED_DECISIONS = {"demo": 3, "train": 14, "train_cw": 14, "train_fig": 14, "train_zig": 14, "test": 12}
DEMO_FRAMES = 550


def _start_edge(graph: RoadGraph, rng: np.random.Generator) -> tuple[Node, Node]:
    """A long two-way road between two junctions (>= 3 roads each end when possible), in a drivable direction."""
    def length(e):
        return float(np.sum(np.linalg.norm(np.diff(graph.edges[e], axis=0), axis=1)))

    cands = [e for e in graph.edges if e not in {(a, b) for a, b in graph.oneway} and length(e) >= 100.0
             and min(graph.degree(e[0]), graph.degree(e[1])) >= 2]
    if not cands:
        cands = [e for e in graph.edges if graph.degree(e[0]) >= 2 and graph.degree(e[1]) >= 2]
    a, b = cands[int(rng.integers(len(cands)))]
    return (a, b) if rng.random() < 0.5 else (b, a)


def _choose(graph: RoadGraph, route: list[Node], used: set, counts: dict[str, int],
            rng: np.random.Generator) -> Node | None:
    """The next node after ``route[-1]``; None if every way out is a dead end."""
    opts = {w: nb for w, nb in junction_options(graph, route[-2], route[-1]).items() if graph.degree(nb) >= 2}
    if not opts:
        return None
    fresh = {w: nb for w, nb in opts.items() if frozenset((route[-1], nb)) not in used}
    pool = fresh or opts
    if len(pool) > 1 and rng.random() < 0.75:
        least = min(counts[w] for w in pool)
        pool = {w: nb for w, nb in pool.items() if counts[w] == least}
    ways = sorted(pool)
    return pool[ways[int(rng.integers(len(ways)))]]


def plan_nodes(graph: RoadGraph, decisions: int, rng: np.random.Generator, max_nodes: int = 400) -> list[Node]:
    """A node sequence with ``decisions`` junction decisions, then one road beyond the last."""
    a, b = _start_edge(graph, rng)
    route, used = [a, b], {frozenset((a, b))}
    counts = {"straight": 0, "left": 0, "right": 0}
    made = 0
    while len(route) < max_nodes:
        offered = junction_options(graph, route[-2], route[-1])
        nxt = _choose(graph, route, used, counts, rng)
        if nxt is None:
            break
        if len(offered) >= 2:
            if made == decisions:
                break
            made += 1
            counts[next(w for w, nb in offered.items() if nb == nxt)] += 1
        used.add(frozenset((route[-1], nxt)))
        route.append(nxt)
    if made < decisions:
        raise NavvizError(f"could not plan {decisions} junction decisions on this world (made {made})")
    return route


def route_spec(graph: RoadGraph, name: str, world_seed: int, decisions: int | None = None) -> RouteSpec:
    """The route ``name`` on ``graph``: the legacy hand-written one on ``grid-v1``, else planned."""
    if graph.layout == "grid-v1" and name in ROUTES:
        return ROUTES[name]
    n = decisions if name == "tour" else PLANNED_DECISIONS.get(name)
    if n is None or n < 1:
        raise NavvizError(f"route {name!r}: need a positive number of decisions, got {n}")
    rng = np.random.default_rng([world_seed, zlib.crc32(name.encode()), n, 31])
    nodes = plan_nodes(graph, n, rng)
    return RouteSpec(tuple(nodes), 15.0, 25.0, DEMO_FRAMES if name == "demo" else None)


__all__ = ["PLANNED_DECISIONS", "plan_nodes", "route_spec"]
