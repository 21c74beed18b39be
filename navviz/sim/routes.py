"""The named routes over the campus grid (node = (column, row), see ``navviz.sim.roads``).

``demo``: short, through a T-junction (straight), a T-junction (left) and a crossroad.
``train``: a counter-clockwise loop; every turn it takes is a left turn.
``train_cw``, ``train_fig``, ``train_zig``: further training drives that turn right, go
straight through junctions that offer turns, and turn left after right, so a model sees
every decision at T-junctions and crossroads (drive them in other world seeds than the
test drive, which keeps the test world unseen).
``test``: a longer tour in the same world that also turns right and drives the loop's
junctions in the other direction, along the curved east road.
"""

from __future__ import annotations

from dataclasses import dataclass

from navviz.sim.roads import Node


@dataclass(frozen=True)
class RouteSpec:
    """A route: node sequence, where the drive starts and ends (metres from the lane path's
    start / before its end) and its default frame cap."""

    nodes: tuple[Node, ...]
    start_m: float
    end_margin_m: float
    default_frames: int | None


ROUTES: dict[str, RouteSpec] = {
    "demo": RouteSpec(((0, 0), (1, 0), (2, 0), (2, 1), (2, 2)), 70.0, 25.0, 550),
    "train": RouteSpec(((0, 0), (1, 0), (2, 0), (2, 1), (1, 1), (0, 1), (0, 0)), 15.0, 25.0, None),
    # (0,1) right, (1,1) straight, (2,1) right, (2,0) right, (1,0) straight
    "train_cw": RouteSpec(((0, 0), (0, 1), (1, 1), (2, 1), (2, 0), (1, 0), (0, 0)), 15.0, 25.0, None),
    # (1,1) straight, (1,2) right, (2,2) right, (2,1) left, (3,1) right, (3,0) right, (2,0) straight
    "train_fig": RouteSpec(((1, 0), (1, 1), (1, 2), (2, 2), (2, 1), (3, 1), (3, 0), (2, 0), (1, 0)), 15.0, 25.0, None),
    # (1,2) right, (1,1) left, (2,1) left, (2,2) right, (3,2) right, (3,1) straight
    "train_zig": RouteSpec(((0, 2), (1, 2), (1, 1), (2, 1), (2, 2), (3, 2), (3, 1), (3, 0)), 15.0, 25.0, None),
    "test": RouteSpec(
        ((0, 0), (0, 1), (1, 1), (2, 1), (2, 0), (3, 0), (3, 1), (3, 2), (2, 2), (1, 2), (1, 1), (1, 0), (0, 0)),
        15.0, 25.0, None,
    ),
}
