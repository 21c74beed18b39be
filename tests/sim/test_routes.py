"""The named routes: drivable on every world's grid, and the training tours cover every decision."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.sim.paths import lane_path
from navviz.sim.roads import build_road_graph
from navviz.sim.routes import ROUTES


def decisions(graph, nodes) -> list[tuple[int, str]]:
    """(number of roads at the node, 'left'/'right'/'straight') at every interior node of a route."""
    degree = {n: 0 for n in graph.nodes}
    for a, b in graph.edges:
        degree[a] += 1
        degree[b] += 1
    out = []
    for prev, node, nxt in zip(nodes[:-2], nodes[1:-1], nodes[2:]):
        d_in = graph.nodes[node] - graph.nodes[prev]
        d_out = graph.nodes[nxt] - graph.nodes[node]
        cross = d_in[0] * d_out[1] - d_in[1] * d_out[0]
        turn = np.degrees(np.arctan2(cross, d_in @ d_out))
        out.append((degree[node], "left" if turn > 45 else "right" if turn < -45 else "straight"))
    return out


@pytest.mark.parametrize("world_seed", [0, 1, 2, 3])
@pytest.mark.parametrize("name", sorted(ROUTES))
def test_every_route_drives_along_roads(name, world_seed):
    graph = build_road_graph(world_seed)
    nodes = ROUTES[name].nodes
    for a, b in zip(nodes[:-1], nodes[1:]):
        assert (a, b) in graph.edges or (b, a) in graph.edges, f"{name}: no road {a} -> {b}"
    path = lane_path(graph, nodes)
    assert path.length_m > ROUTES[name].start_m + ROUTES[name].end_margin_m


def test_training_tours_take_every_decision_where_there_is_a_choice():
    graph = build_road_graph(1)
    seen = set()
    for name in ("train", "train_cw", "train_fig", "train_zig"):
        seen |= {(deg, turn) for deg, turn in decisions(graph, ROUTES[name].nodes) if deg >= 3}
    # T-junctions (3 roads) and crossroads (4 roads): straight, left and right at both
    assert {(3, "left"), (3, "right"), (3, "straight"), (4, "left"), (4, "right"), (4, "straight")} <= seen
    assert [t for _, t in decisions(graph, ROUTES["train"].nodes)].count("right") == 0  # the old loop: left only
