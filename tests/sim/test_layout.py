"""The procedural layout proc-v1: a world seed draws the roads, and every named route plans on it."""

from __future__ import annotations

import numpy as np
import pytest

from navviz.errors import NavvizError
from navviz.session import classes as C
from navviz.sim.config import SimConfig, SimConfigError
from navviz.sim.layout import TEST_WORLDS, TRAIN_WORLDS, VAL_WORLDS, build_procedural_graph
from navviz.sim.paths import junction_options, lane_path
from navviz.sim.planner import route_spec
from navviz.sim.roads import build_road_graph
from navviz.sim.world import build_world

SEEDS = (0, 1, 2, 3, 3000)


def _arm_angles(graph, node) -> list[float]:
    """Angles (deg) between consecutive roads leaving ``node``."""
    dirs = []
    for nb in graph.neighbours(node):
        line = graph.centre_line(node, nb)
        d = line[min(12, len(line) - 1)] - line[0]
        dirs.append(np.degrees(np.arctan2(d[1], d[0])))
    dirs = sorted(dirs)
    return [float(b - a) for a, b in zip(dirs, dirs[1:] + [dirs[0] + 360.0])]


def _chord_distance(line: np.ndarray) -> np.ndarray:
    """(n,) distance of each point of a polyline from its chord."""
    d = (line[-1] - line[0]) / np.linalg.norm(line[-1] - line[0])
    rel = line - line[0]
    return np.abs(rel[:, 0] * d[1] - rel[:, 1] * d[0])


@pytest.mark.parametrize("seed", SEEDS)
def test_a_world_has_every_kind_of_road(seed: int) -> None:
    g = build_procedural_graph(seed)
    x0, y0, x1, y1 = g.bounds_m(0.0)
    assert (x1 - x0) * (y1 - y0) >= 1e6  # at least 1 km^2
    degree = {n: g.degree(n) for n in g.nodes}
    assert sum(d == 1 for d in degree.values()) >= 2  # dead ends
    assert sum(d == 3 for d in degree.values()) >= 5  # T (and Y) junctions
    assert sum(d == 4 for d in degree.values()) >= 2  # crossroads
    assert len(g.oneway) >= 3  # a roundabout ring: one-way, at least three arcs
    widths = {g.profile(e).half_m for e in g.edges}
    assert len(widths) >= 3  # roads of different widths
    # curved roads: some edges leave their chord by metres
    bow = [_chord_distance(e).max() for e in g.edges.values()]
    assert sum(b > 5.0 for b in bow) >= 3
    # angled roads: junction angles far from the grid's right angles, and acute (Y-like) ones
    angles = [a for n in g.nodes if degree[n] >= 3 and n[0] < 300 for a in _arm_angles(g, n)]
    assert min(angles) < 70.0
    assert any(abs(a - 90.0) > 15.0 for a in angles)


def test_a_world_seed_changes_the_roads() -> None:
    a, b = build_procedural_graph(0), build_procedural_graph(1)
    assert a.layout == b.layout == "proc-v1"
    assert sorted(a.edges) != sorted(b.edges) or any(
        not np.allclose(a.nodes[n], b.nodes[n], atol=20.0) for n in a.nodes if n in b.nodes)
    degrees = lambda g: sorted(g.degree(n) for n in g.nodes)  # noqa: E731
    assert degrees(a) != degrees(b) or len(a.edges) != len(b.edges)
    again = build_procedural_graph(0)  # and the same seed gives the same network
    assert sorted(again.edges) == sorted(a.edges)
    assert all(np.array_equal(again.edges[e], a.edges[e]) for e in a.edges)


def test_the_legacy_grid_is_untouched() -> None:
    g = build_road_graph(0)
    assert g.layout == "grid-v1" and not g.profiles and not g.oneway
    assert SimConfig().layout == "grid-v1"
    with pytest.raises(SimConfigError):
        SimConfig(layout="moon")


@pytest.mark.parametrize("seed", SEEDS)
def test_every_way_out_of_a_junction_is_a_distinct_probe(seed: int) -> None:
    g = build_procedural_graph(seed)
    for n in g.nodes:
        for prev in g.neighbours(n):
            if g.allowed(prev, n):
                ways = [m for m in g.neighbours(n) if m != prev and g.allowed(n, m)]
                assert len(junction_options(g, prev, n)) == len(ways)


def test_a_roundabout_is_driven_counter_clockwise_only() -> None:
    g = build_procedural_graph(0)
    a, b = next(iter(sorted(g.oneway)))
    assert g.allowed(a, b) and not g.allowed(b, a)
    arc = g.centre_line(a, b)
    centre = arc.mean(0)  # about the ring's centre side; the turn from a to b is to the left
    u, v = arc[1] - arc[0], centre - arc[0]
    assert u[0] * v[1] - u[1] * v[0] > 0


@pytest.mark.parametrize("seed", SEEDS)
@pytest.mark.parametrize("name", ["demo", "test", "train"])
def test_named_routes_plan_on_every_world(seed: int, name: str) -> None:
    g = build_procedural_graph(seed)
    spec = route_spec(g, name, seed)
    path = lane_path(g, spec.nodes)  # raises if two consecutive nodes share no road
    assert path.length_m > spec.start_m + spec.end_margin_m + 100.0
    decisions = [j for j in path.junctions if len(j.options) >= 2]
    assert len(decisions) >= {"demo": 3, "test": 12, "train": 14}[name]
    taken = {j.taken for j in decisions}
    if name != "demo":
        assert taken == {"straight", "left", "right"}
    assert all(g.allowed(a, b) for a, b in zip(spec.nodes, spec.nodes[1:]))
    assert route_spec(g, name, seed) == spec  # the plan depends on the world and the name only


def test_a_tour_makes_the_decisions_asked_for() -> None:
    g = build_procedural_graph(2)
    for n in (1, 5, 20):
        path = lane_path(g, route_spec(g, "tour", 2, n).nodes)
        assert sum(len(j.options) >= 2 for j in path.junctions) == n
    with pytest.raises(NavvizError):
        route_spec(g, "tour", 2, 0)


def test_the_splits_are_disjoint() -> None:
    assert not (set(TRAIN_WORLDS) & set(VAL_WORLDS) or set(TRAIN_WORLDS) & set(TEST_WORLDS)
                or set(VAL_WORLDS) & set(TEST_WORLDS))


def test_a_procedural_world_paints_its_roads_with_their_own_width() -> None:
    w = build_world(1, "proc-v1")
    g = w.graph
    by_width = {}
    for e, line in g.edges.items():
        by_width.setdefault(g.profile(e).half_m, []).append(line)
    for half, lines in by_width.items():
        if half == 5.0:
            continue  # ring arcs: their centre's side is the island
        mid = np.array([ln[len(ln) // 2] for ln in lines])
        d = np.array([ln[len(ln) // 2 + 1] - ln[len(ln) // 2] for ln in lines])
        left = np.stack([-d[:, 1], d[:, 0]], 1) / np.linalg.norm(d, axis=1, keepdims=True)
        inside = w.class_at(mid + (half - 0.4) * left)
        outside = w.class_at(mid + (half + 0.8) * left)
        assert np.mean(np.isin(inside, (C.ROAD, C.LANE_MARKING))) > 0.9, half
        assert np.mean(np.isin(outside, (C.ROAD, C.LANE_MARKING))) < 0.3, half


@pytest.mark.parametrize("seed", SEEDS)
def test_every_road_is_long_enough_for_its_junction_curves(seed: int) -> None:
    from navviz.sim.paths import TRIM_M

    g = build_procedural_graph(seed)
    for line in g.edges.values():
        assert np.sum(np.linalg.norm(np.diff(line, axis=0), axis=1)) > 2 * TRIM_M + 1.0
