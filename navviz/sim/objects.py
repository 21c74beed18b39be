"""Static objects of the campus: buildings, trees, poles and parked cars, placed by seed.

Objects only go where the ground raster allows: buildings on open grass away from every
road, trees on the grass verge, poles on the sidewalk by the curb, parked cars in the
strip outside the solid edge line, never near a junction.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from navviz.session import classes as C
from navviz.sim.boxes import Boxes
from navviz.sim.paths import offset_right, trim
from navviz.sim.roads import CURB_M, SIDEWALK_M

if TYPE_CHECKING:
    from navviz.sim.world import World

BUILDING_RGB = np.array([[0.82, 0.76, 0.66], [0.70, 0.70, 0.72], [0.66, 0.38, 0.30], [0.90, 0.89, 0.86],
                         [0.55, 0.58, 0.62]], np.float32)
CAR_RGB = np.array([[0.85, 0.85, 0.87], [0.15, 0.15, 0.17], [0.60, 0.08, 0.08], [0.15, 0.25, 0.55],
                    [0.55, 0.56, 0.58], [0.85, 0.80, 0.30], [0.25, 0.40, 0.28]], np.float32)
TREE_TRUNK_RGB = (0.36, 0.27, 0.18)
POLE_RGB = (0.45, 0.46, 0.48)


class BoxList:
    """Accumulates boxes; ``add`` returns nothing, ``boxes()`` freezes them."""

    def __init__(self, first_instance: int = 1) -> None:
        self.rows: list[tuple] = []
        self.next_instance = first_instance

    def new_instance(self) -> int:
        self.next_instance += 1
        return self.next_instance - 1

    def add(self, xy, z0, z1, half_l, half_w, yaw, cls, inst, rgb) -> None:
        self.rows.append((float(xy[0]), float(xy[1]), z0, z1, half_l, half_w, float(yaw), cls, inst, *rgb))

    def boxes(self) -> Boxes:
        if not self.rows:
            return Boxes.empty()
        a = np.array(self.rows, dtype=np.float64)
        return Boxes(a[:, 0:2].copy(), a[:, 2:4].copy(), a[:, 4:6].copy(), a[:, 6].copy(), a[:, 7].astype(np.uint8),
                     a[:, 8].astype(np.int32), a[:, 9:12].astype(np.float32))


def add_car(out: BoxList, xy, yaw: float, cls: int, rgb) -> int:
    """A car as body + cabin boxes (4.5 x 1.8 x 1.5 m), centred on ``xy``; returns its instance."""
    inst = out.new_instance()
    out.add(xy, 0.0, 0.95, 2.25, 0.9, yaw, cls, inst, rgb)
    dark = 0.6 * np.asarray(rgb) + 0.1
    back = np.asarray(xy) - 0.3 * np.array([np.cos(yaw), np.sin(yaw)])
    out.add(back, 0.95, 1.5, 1.25, 0.82, yaw, cls, inst, dark)
    return inst


def _free(world: World, blocked: np.ndarray, xy: np.ndarray) -> bool:
    """True if the points ``xy (n, 2)`` lie on grass and on no blocked 1 m cell."""
    if not np.all(world.class_at(xy) == C.GRASS):
        return False
    ij = np.floor((xy - world.x0_y0) / 1.0).astype(int)
    h, w = blocked.shape
    ok = (ij[:, 0] >= 0) & (ij[:, 0] < w) & (ij[:, 1] >= 0) & (ij[:, 1] < h)
    return bool(ok.all() and not blocked[ij[:, 1], ij[:, 0]].any())


def _block(blocked: np.ndarray, world: World, xy: np.ndarray, pad_m: float) -> None:
    lo = np.floor(xy.min(0) - pad_m - world.x0_y0).astype(int)
    hi = np.ceil(xy.max(0) + pad_m - world.x0_y0).astype(int)
    blocked[max(lo[1], 0) : hi[1], max(lo[0], 0) : hi[0]] = True


def place_buildings(world: World, rng: np.random.Generator, out: BoxList, blocked: np.ndarray,
                    tries: int | None = None) -> None:
    """Rejection-sample buildings on open grass with 4 m clearance from everything
    (``tries``: 600 in the legacy grid, about 600 per 0.2 km^2 in larger worlds)."""
    xa, ya = world.x0_y0
    h, w = world.ground_class.shape
    xb, yb = xa + w * world.res_m, ya + h * world.res_m
    if tries is None:
        tries = 600 if world.graph.layout == "grid-v1" else int(600 * (xb - xa) * (yb - ya) / 2e5)
    for _ in range(tries):
        hl, hw = rng.uniform(7, 22), rng.uniform(5, 12)
        c = rng.uniform([xa + 5, ya + 5], [xb - 5, yb - 5])
        yaw = rng.choice([0.0, np.pi / 2]) + rng.normal(0, 0.03)
        u = np.stack(np.meshgrid(np.linspace(-hl - 4, hl + 4, 9), np.linspace(-hw - 4, hw + 4, 7)), -1).reshape(-1, 2)
        cs, sn = np.cos(yaw), np.sin(yaw)
        pts = c + u @ np.array([[cs, sn], [-sn, cs]])
        if not _free(world, blocked, pts):
            continue
        rgb = BUILDING_RGB[rng.integers(len(BUILDING_RGB))] * rng.uniform(0.9, 1.05)
        out.add(c, 0.0, rng.uniform(5.0, 16.0), hl, hw, yaw, C.BUILDING, out.new_instance(), np.clip(rgb, 0, 1))
        _block(blocked, world, pts, 1.0)


def _along(edge: np.ndarray, lateral_m: float, spacing: tuple[float, float], rng, end_gap_m: float):
    """Positions and headings along an edge at ``lateral_m`` right of it, random spacing."""
    line = trim(offset_right(edge, lateral_m), end_gap_m, end_gap_m)
    if len(line) < 2:
        return
    s = rng.uniform(0, spacing[1])
    while s < 0.25 * (len(line) - 1):
        k = int(s / 0.25)
        d = line[min(k + 1, len(line) - 1)] - line[max(k - 1, 0)]
        yield line[k], float(np.arctan2(d[1], d[0]))
        s += rng.uniform(*spacing)


def place_roadside(world: World, rng: np.random.Generator, out: BoxList, blocked: np.ndarray) -> None:
    """Trees on the verge, poles by the curb, parked cars in the parking strips."""
    for key, edge in world.graph.edges.items():
        profile = world.graph.profile(key)
        verge = profile.half_m + CURB_M + SIDEWALK_M + 1.6
        for side in (-1.0, 1.0):
            for xy, _ in _along(edge, side * verge, (9.0, 20.0), rng, 14.0):
                if _free(world, blocked, xy[None]):
                    inst = out.new_instance()
                    out.add(xy, 0.0, rng.uniform(2.2, 3.0), 0.18, 0.18, rng.uniform(0, 1.5), C.TREE, inst, TREE_TRUNK_RGB)
                    r = rng.uniform(1.3, 2.1)
                    green = np.array([0.22, 0.42, 0.16]) * rng.uniform(0.7, 1.2)
                    out.add(xy, 2.0, rng.uniform(5.0, 7.5), r, r, rng.uniform(0, 1.5), C.TREE, inst, np.clip(green, 0, 1))
            for xy, yaw in _along(edge, side * (profile.half_m + CURB_M + 0.35), (28.0, 45.0), rng, 12.0):
                out.add(xy, 0.0, 5.5, 0.1, 0.1, yaw, C.POLE, out.new_instance(), POLE_RGB)
            if rng.random() < 0.5 or profile.parking_m is None:
                continue
            for xy, yaw in _along(edge, side * profile.parking_m, (5.5, 9.0), rng, 20.0):
                if rng.random() < 0.65:
                    heading = yaw if side > 0 else yaw + np.pi
                    add_car(out, xy, heading + rng.normal(0, 0.02), C.PARKED_CAR, CAR_RGB[rng.integers(len(CAR_RGB))])


def place_static_objects(world: World, seed: int) -> Boxes:
    """All static boxes of the world of ``seed`` (``world.static`` is ignored)."""
    rng = np.random.default_rng([seed, 2])
    h, w = world.ground_class.shape
    blocked = np.zeros((int(h * world.res_m) + 1, int(w * world.res_m) + 1), bool)
    out = BoxList()
    place_buildings(world, rng, out, blocked)
    place_roadside(world, rng, out, blocked)
    return out.boxes()
