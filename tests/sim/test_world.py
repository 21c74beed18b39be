"""The campus: roads where the graph says, objects off the road, same seed same world."""

from __future__ import annotations

import numpy as np

from navviz.session import classes as C
from navviz.sim.paths import lane_path, offset_right
from navviz.sim.roads import GRID_COLS, GRID_ROWS, PARKING_OFFSET_M, ROAD_HALF_M
from navviz.sim.world import build_world


def test_network_has_crossroads_t_junctions_and_curves(world):
    deg = [world.graph.degree(n) for n in world.graph.nodes]
    assert deg.count(4) >= 1 and deg.count(3) >= 1
    def bow_m(e):
        d = (e[-1] - e[0]) / np.linalg.norm(e[-1] - e[0])
        return np.abs((e - e[0]) @ np.array([-d[1], d[0]])).max()

    assert max(bow_m(e) for e in world.graph.edges.values()) > 8.0, "no curved road"
    assert len(world.graph.nodes) == GRID_COLS * GRID_ROWS


def test_ground_classes_follow_the_cross_section(world):
    e = world.graph.edges[((0, 1), (1, 1))]
    mid = e[20:-20]
    assert np.isin(world.class_at(offset_right(mid, 1.75)), C.DRIVABLE).all()
    assert (world.class_at(offset_right(mid, ROAD_HALF_M + 1.5)) == C.SIDEWALK).mean() > 0.95
    def marked(offset_m):  # a marking within 0.15 m of this offset
        return np.any([world.class_at(offset_right(mid, offset_m + d)) == C.LANE_MARKING for d in (-0.15, 0, 0.15)], 0)

    assert marked(-3.6).mean() > 0.95 and marked(3.6).mean() > 0.95  # solid edge lines
    assert 0.3 < marked(0.0).mean() < 0.7  # dashed centre line
    assert not marked(1.75).any()  # lanes themselves are clear


def test_objects_keep_off_the_lanes(world):
    b = world.static
    corners = b.corners_xy().reshape(-1, 2)
    cls = np.repeat(b.cls, 4)
    on_road = np.isin(world.class_at(corners), C.DRIVABLE)
    assert not on_road[cls != C.PARKED_CAR].any()
    # parked cars sit in the strip outside the edge line, never in a lane
    path = lane_path(world.graph, [(0, 0), (1, 0), (2, 0), (2, 1), (2, 2)])
    cars = b.center_xy[b.cls == C.PARKED_CAR]
    d = np.linalg.norm(path.xy_m[:, None] - cars[None], axis=2).min(0)
    assert d.min() > PARKING_OFFSET_M - 1.75 - 0.5


def test_same_seed_same_world_other_seed_other_world(world):
    again = build_world(0)
    assert np.array_equal(again.ground_class, world.ground_class)
    assert np.array_equal(again.static.center_xy, world.static.center_xy)
    other = build_world(1)
    assert not np.array_equal(other.static.center_xy[:10], world.static.center_xy[:10])
