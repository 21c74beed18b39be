"""Moving objects: traffic cars, cyclists and pedestrians, spawned per drive seed.

Vehicles drive random routes over the road graph (no U-turns) in their lane; cyclists ride
near the right edge; pedestrians walk up and down the sidewalks. ``moving_boxes`` turns
their current state into boxes for the renderer, with one stable instance id each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navviz.session import classes as C
from navviz.sim.boxes import Boxes
from navviz.sim.driver import Vehicle
from navviz.sim.objects import CAR_RGB, BoxList, add_car
from navviz.sim.paths import LanePath, junction_options, lane_path, offset_right, trim
from navviz.sim.roads import CURB_M, LANE_OFFSET_M, SIDEWALK_M, Node, RoadGraph

CYCLIST_OFFSET_M = LANE_OFFSET_M + 0.9


@dataclass
class Pedestrian:
    """Walks back and forth along ``line_xy (n, 2)`` (0.25 m samples) at ``speed_mps``."""

    ident: int
    line_xy: np.ndarray
    s_m: float
    speed_mps: float
    direction: float = 1.0

    def xy_m(self) -> np.ndarray:
        k = min(int(self.s_m / 0.25), len(self.line_xy) - 1)
        return self.line_xy[k]

    def heading(self) -> float:
        k = min(int(self.s_m / 0.25), len(self.line_xy) - 2)
        d = (self.line_xy[k + 1] - self.line_xy[k]) * self.direction
        return float(np.arctan2(d[1], d[0]))

    def step(self, dt: float, vehicles_xy: np.ndarray | None = None) -> None:
        self.s_m += self.direction * self.speed_mps * dt
        end = 0.25 * (len(self.line_xy) - 1)
        if not 0.0 <= self.s_m <= end:
            self.direction = -self.direction
            self.s_m = float(np.clip(self.s_m, 0.0, end))


@dataclass
class Crosser:
    """Crosses the road between sidewalk points ``a`` and ``b`` (2,) and back, waiting at the curb
    until no vehicle is within CROSS_CLEAR_M of the crossing; vehicles then yield to it."""

    ident: int
    a: np.ndarray
    b: np.ndarray
    speed_mps: float
    wait_s: float
    t_s: float = 0.0  # progress 0..1 across the road, or waiting time at a curb
    crossing: bool = False
    along: float = 0.0  # 0..1 from a to b

    def xy_m(self) -> np.ndarray:
        return self.a + self.along * (self.b - self.a)

    def heading(self) -> float:
        d = self.b - self.a
        return float(np.arctan2(d[1], d[0]))

    def step(self, dt: float, vehicles_xy: np.ndarray | None = None) -> None:
        if not self.crossing:
            self.t_s += dt
            mid = 0.5 * (self.a + self.b)
            clear = vehicles_xy is None or len(vehicles_xy) == 0 or np.linalg.norm(vehicles_xy - mid, axis=1).min() > CROSS_CLEAR_M
            if self.t_s >= self.wait_s and clear:
                self.crossing, self.t_s = True, 0.0
            return
        self.along += self.speed_mps * dt / float(np.linalg.norm(self.b - self.a))
        if self.along >= 1.0:
            self.a, self.b, self.along, self.crossing = self.b, self.a, 0.0, False


CROSS_CLEAR_M = 40.0


def random_route(graph: RoadGraph, rng: np.random.Generator, prefix: list[Node], n_nodes: int) -> list[Node]:
    """A route of ``n_nodes`` nodes starting with ``prefix`` (>= 2 nodes), random turns, no U-turns."""
    route = list(prefix)
    while len(route) < n_nodes:
        opts = list(junction_options(graph, route[-2], route[-1]).values())
        if not opts:
            opts = [route[-2]]  # dead end: turn around
        route.append(opts[int(rng.integers(len(opts)))])
    return route


def _clear(xy: np.ndarray, taken: list[np.ndarray], gap_m: float) -> bool:
    return all(np.linalg.norm(xy - t) > gap_m for t in taken)


def spawn_vehicles(graph: RoadGraph, ego: Vehicle, rng: np.random.Generator, n_cars: int, n_cyclists: int,
                   lead_car: bool = True) -> list[Vehicle]:
    """Ego first, then traffic on random routes, spread out (>= 15 m apart at the start)."""
    vehicles = [ego]
    taken = [ego.pose()[0]]
    edges = list(graph.edges)
    if lead_car and len(ego.path.nodes) > 2:
        path = lane_path(graph, random_route(graph, rng, list(ego.path.nodes[:4]), 40))
        s = ego.s_m + 45.0
        vehicles.append(Vehicle(1, path, s, cruise_mps=float(rng.uniform(5.5, 7.0))))
        taken.append(path.at(s)[0])
    for k in range(n_cars + n_cyclists):
        cyclist = k >= n_cars
        for _ in range(50):
            a, b = edges[int(rng.integers(len(edges)))]
            if rng.random() < 0.5:
                a, b = b, a
            if not graph.allowed(a, b):
                a, b = b, a
            path = lane_path(graph, random_route(graph, rng, [a, b], 40), CYCLIST_OFFSET_M if cyclist else LANE_OFFSET_M)
            s = float(rng.uniform(12.0, 60.0))  # outside the start junction zone
            xy = path.at(s)[0]
            if _clear(xy, taken, 15.0):
                break
        else:
            continue
        taken.append(xy)
        if cyclist:
            vehicles.append(Vehicle(len(vehicles), path, s, float(rng.uniform(3.5, 5.0)), 1.8, 0.6, 0.9))
        else:
            vehicles.append(Vehicle(len(vehicles), path, s, float(rng.uniform(5.0, 9.0))))
    return vehicles


def spawn_pedestrians(graph: RoadGraph, rng: np.random.Generator, n: int, first_ident: int) -> list[Pedestrian]:
    """Pedestrians on random sidewalks, away from the junctions."""
    keys = list(graph.edges)
    out = []
    for k in range(n):
        key = keys[int(rng.integers(len(keys)))]
        e, half = graph.edges[key], graph.profile(key).half_m
        side = float(rng.choice([-1.0, 1.0]))
        line = trim(offset_right(e, side * (half + CURB_M + SIDEWALK_M * rng.uniform(0.3, 0.7))), 14.0, 14.0)
        if len(line) < 8:
            continue
        out.append(Pedestrian(first_ident + k, line, float(rng.uniform(0, 0.25 * (len(line) - 1))),
                              float(rng.uniform(1.0, 1.6)), float(rng.choice([-1.0, 1.0]))))
    return out


def spawn_crossers(graph: RoadGraph, rng: np.random.Generator, n: int, first_ident: int) -> list[Crosser]:
    """Pedestrians who cross the road mid-block (at least 30 m from any junction)."""
    keys = list(graph.edges)
    out = []
    for k in range(n):
        key = keys[int(rng.integers(len(keys)))]
        e, half = graph.edges[key], graph.profile(key).half_m + CURB_M + 0.8
        i = int(rng.integers(30, max(len(e) - 30, 31)))
        if i >= len(e) - 1:
            continue
        d = (e[i + 1] - e[i]) / np.linalg.norm(e[i + 1] - e[i])
        left = np.array([-d[1], d[0]])
        a, b = e[i] - half * left, e[i] + half * left
        if rng.random() < 0.5:
            a, b = b, a
        out.append(Crosser(first_ident + k, a, b, float(rng.uniform(1.1, 1.5)), float(rng.uniform(2.0, 25.0))))
    return out


def moving_boxes(vehicles: list[Vehicle], pedestrians: list, first_instance: int, colours: np.ndarray) -> Boxes:
    """Boxes of every vehicle but the ego (index 0) and every pedestrian, instance ids stable per agent."""
    out = BoxList()
    for v in vehicles[1:]:
        xy, h = v.pose()
        c = xy + v.centre_ahead_m * np.array([np.cos(h), np.sin(h)])
        out.next_instance = first_instance + v.ident
        if v.width_m < 1.0:
            inst = out.new_instance()
            out.add(c, 0.0, 1.75, v.length_m / 2, v.width_m / 2, h, C.CYCLIST, inst, colours[v.ident % len(colours)])
        else:
            add_car(out, c, h, C.MOVING_CAR, CAR_RGB[v.ident % len(CAR_RGB)])
    for p in pedestrians:
        out.next_instance = first_instance + p.ident
        out.add(p.xy_m(), 0.0, 1.75, 0.22, 0.28, p.heading(), C.PEDESTRIAN, out.new_instance(), colours[p.ident % len(colours)])
    return out.boxes()


__all__ = ["LanePath", "Pedestrian", "moving_boxes", "random_route", "spawn_pedestrians", "spawn_vehicles"]
