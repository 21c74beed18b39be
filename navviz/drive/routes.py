"""Which route a closed-loop run drives: a named route of the simulator, or a node list.

A name is the simulator's (``navviz.sim.planner.route_spec``: the hand-written routes on the
``grid-v1`` layout, routes planned per world seed on ``proc-v1``); ``"0,0;0,1;1,1"`` is a
route through those road-graph nodes. A route whose consecutive nodes share no road cannot
be planned in that world: ``DriveError`` names the missing road.
"""

from __future__ import annotations

import numpy as np

from navviz.drive.config import DriveError
from navviz.errors import NavvizError
from navviz.sim.layout import DEFAULT_LAYOUT, build_procedural_graph
from navviz.sim.paths import LanePath, lane_path
from navviz.sim.planner import PLANNED_DECISIONS, route_spec
from navviz.sim.roads import Node, RoadGraph, build_road_graph
from navviz.sim.routes import ROUTES

NAMES = tuple(sorted(set(ROUTES) | set(PLANNED_DECISIONS)))


def road_graph(world_seed: int, layout: str = DEFAULT_LAYOUT) -> RoadGraph:
    """The road network of a world (without its ground raster and objects: cheap)."""
    return build_road_graph(world_seed) if layout == DEFAULT_LAYOUT else build_procedural_graph(world_seed)


def parse_nodes(route: str, graph: RoadGraph | None = None, world_seed: int = 0) -> tuple[Node, ...]:
    """The node sequence of a route name (on ``graph``: planned per world on ``proc-v1``) or
    an ``"i,j;i,j;..."`` spec."""
    if route in NAMES:
        if graph is None or graph.layout == DEFAULT_LAYOUT:
            if route in ROUTES:
                return tuple(ROUTES[route].nodes)
        try:
            if graph is None:  # a name that only a procedural world has
                raise NavvizError(f"route {route!r} needs a world graph")
            return tuple(route_spec(graph, route, world_seed).nodes)
        except NavvizError as exc:
            raise DriveError(f"route {route!r} cannot be planned in world {world_seed}: {exc}") from exc
    try:
        nodes = tuple(tuple(int(v) for v in part.split(",")) for part in route.split(";") if part.strip())
    except ValueError:
        nodes = ()
    if len(nodes) < 2 or any(len(n) != 2 for n in nodes):
        raise DriveError(f"route {route!r}: expected one of {', '.join(NAMES)} or nodes like '0,0;0,1;1,1'")
    return nodes  # type: ignore[return-value]


def plan_route(graph: RoadGraph, route: str, world_seed: int) -> LanePath:
    """The lane path of ``route`` in a world's road graph; DriveError when it cannot be planned."""
    nodes = parse_nodes(route, graph, world_seed)
    for n in nodes:
        if n not in graph.nodes:
            raise DriveError(f"route {route!r} cannot be planned in world {world_seed}: no junction {n}")
    for a, b in zip(nodes[:-1], nodes[1:]):
        if (a, b) not in graph.edges and (b, a) not in graph.edges:
            raise DriveError(f"route {route!r} cannot be planned in world {world_seed}: no road from {a} to {b}")
    for a, b, c in zip(nodes[:-2], nodes[1:-1], nodes[2:]):
        if a == c:
            raise DriveError(f"route {route!r} cannot be planned in world {world_seed}: a U-turn at {b}")
    return lane_path(graph, nodes)


def route_legs(name: str, nodes_per_leg: int, graph: RoadGraph | None = None, world_seed: int = 0) -> list[str]:
    """A named route cut into consecutive legs of ``nodes_per_leg`` nodes (sharing end nodes),
    as node specs: shorter routes for a benchmark over many starts."""
    nodes = parse_nodes(name, graph, world_seed)
    step = nodes_per_leg - 1
    return [";".join(f"{i},{j}" for i, j in nodes[k:k + nodes_per_leg]) for k in range(0, len(nodes) - step, step)]


def decision_s_m(path: LanePath, graph: RoadGraph, route: str, world_seed: int) -> float:
    """Arc length on ``path`` of the route's first junction decision; a leg without one (a bend
    through a node of two roads) gives its middle node's."""
    if path.junctions:
        return float(path.junctions[0].s_m)
    nodes = parse_nodes(route, graph, world_seed)
    mid = np.asarray(graph.nodes[nodes[len(nodes) // 2]], float)
    return float(path.s_m[int(np.argmin(np.linalg.norm(path.xy_m - mid, axis=1)))])


def around_decision(path: LanePath, graph: RoadGraph, route: str, world_seed: int, before_m: float,
                    after_m: float) -> tuple[float, float]:
    """(start_m, end_margin_m) of a run that drives from ``before_m`` before the route's junction
    decision to ``after_m`` after it (within the path: 15 m from its start, 25 m from its end)."""
    s = decision_s_m(path, graph, route, world_seed)
    start = max(15.0, s - before_m)
    end = min(path.length_m - 25.0, s + after_m)
    return start, path.length_m - end
