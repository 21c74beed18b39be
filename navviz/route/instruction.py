"""Navigation instructions M: heading-up crops of the plan-view map with the route drawn.

As in the paper's Fig. 3: a square crop of ``extent_m`` metres around a position (precise
pose, GPS fix, or either plus an offset), turned to a heading, with the route drawn as a
coloured line and the vehicle marked. Two styles (``InstructionConfig.style``):

- ``ahead`` (the default, what the shipped weights were trained on): the route from the
  DTW-aligned route point ``ahead_m`` onward, the crop turned to the aligned route heading.
  The line starts where the vehicle really is along the route, whatever the offset.
- ``whole``: the whole drawn route (behind and ahead, with start and goal marks), as a
  map shows it; the crop is centred and turned by the position and heading the condition
  provides (``frame_instruction``), so under an offset or GPS condition nothing derived
  from the precise pose enters it.

Fake instructions (go straight / turn left / turn right) are drawn in the same style; a turn
happens at the next junction ahead when one is in view, else ``default_turn_m`` ahead.
Junctions come from the map's road graph where the session has one (``map/roadgraph.json``,
an OpenStreetMap map), else from the road mask of the raster map.

The crop is one ``cv2.warpAffine`` of the map (output pixel from map pixel, a 2x3 affine)
plus a short polyline, so bulk rendering runs at thousands of frames a second.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import cv2
import numpy as np

from navviz.directions import DIRECTIONS
from navviz.errors import NavvizError
from navviz.maps.roadgraph import RoadGraph, load_road_graph
from navviz.route.align import Alignment, AlignSettings, session_route_points
from navviz.route.junctions import (
    GraphJunctions,
    JunctionAhead,
    RoadColours,
    find_junction_ahead,
    find_junction_on_graph,
)
from navviz.route.points import RoutePoints
from navviz.session.manifest import Georef

if TYPE_CHECKING:
    from navviz.session import Session

# the paper's localization-error levels: offset as a fraction of the instruction image size
LEVELS: dict[str, tuple[float, float]] = {"minor": (0.0, 0.06), "moderate": (0.06, 0.12), "hard": (0.12, 0.18)}
STYLES = ("ahead", "whole")
SOURCES = ("pose", "gps", "gps_only")


@dataclass(frozen=True)
class InstructionConfig:
    """How instructions look. Defaults: 256 px for 22 m, so the paper's levels (0-6, 6-12,
    12-18 % of the image size) are offsets of up to 1.3, 2.6 and 4.0 m."""

    size_px: int = 256  # output is (size_px, size_px, 3)
    extent_m: float = 22.0  # ground side length of the crop, metres
    vehicle_row_frac: float = 0.75  # vehicle row from the top (0.5 = centred; 0.75 shows 16.5 m ahead)
    ahead_m: float = 60.0  # route drawn from the aligned point this far ahead
    route_rgb: tuple[int, int, int] = (220, 30, 30)
    route_width_px: int = 4
    vehicle_rgb: tuple[int, int, int] = (30, 70, 220)
    vehicle_radius_px: int = 4  # 0: no vehicle marker
    outside_rgb: tuple[int, int, int] = (200, 200, 200)  # where the crop leaves the map
    default_turn_m: float = 8.0  # fake turn distance when no junction is in view
    style: str = "ahead"  # "ahead": route from the aligned point on (legacy); "whole": the whole route, start/goal marked
    start_rgb: tuple[int, int, int] = (20, 160, 60)  # whole style: start mark (filled circle)
    goal_rgb: tuple[int, int, int] = (20, 20, 20)  # whole style: goal mark (ringed dot)

    def __post_init__(self) -> None:
        if not 16 <= self.size_px <= 4096:
            raise NavvizError(f"instruction size_px must be in 16..4096, got {self.size_px}")
        if not 0 < self.extent_m <= 10_000:
            raise NavvizError(f"instruction extent_m must be in (0, 10000] m, got {self.extent_m}")
        if not 0.0 < self.vehicle_row_frac < 1.0:
            raise NavvizError(f"vehicle_row_frac must be in (0, 1), got {self.vehicle_row_frac}")
        if self.route_width_px < 1 or self.ahead_m <= 0 or self.default_turn_m <= 0:
            raise NavvizError("route_width_px, ahead_m and default_turn_m must be positive")
        if self.style not in STYLES:
            raise NavvizError(f"instruction style must be one of {', '.join(STYLES)}, got {self.style!r}")

    @property
    def px_per_m(self) -> float:
        return self.size_px / self.extent_m

    def level_range_m(self, level: str) -> tuple[float, float]:
        """The offset range of a level in metres on the ground."""
        lo, hi = _level(level)
        return lo * self.extent_m, hi * self.extent_m


def _level(level: str) -> tuple[float, float]:
    if level not in LEVELS:
        raise NavvizError(f"unknown offset level {level!r}; choose one of {', '.join(LEVELS)}")
    return LEVELS[level]


@dataclass(frozen=True)
class Offset:
    """A localization error applied to the crop: metres left of and ahead of the route
    heading, and a heading error in radians (CCW)."""

    lateral_m: float = 0.0
    longitudinal_m: float = 0.0
    yaw_rad: float = 0.0


def sample_offset(level: str, rng: np.random.Generator, config: InstructionConfig = InstructionConfig()) -> Offset:
    """A random position offset whose size is uniform in the level's range (fraction of the
    image size times ``extent_m``), in a uniformly random direction; no heading error."""
    lo, hi = config.level_range_m(level)
    r, a = rng.uniform(lo, hi), rng.uniform(-np.pi, np.pi)
    return Offset(float(r * np.cos(a)), float(r * np.sin(a)), 0.0)


@dataclass(frozen=True)
class Instruction:
    """A rendered instruction: ``image (S, S, 3) uint8 RGB``; the crop's centre position
    ``center_xy_m`` (2,) and heading (world, radians); ``fake`` (None for the real route);
    ``out_from_world (2, 3)``: output pixel (col, row) from world metres; the junction the
    fake turned at, if one was found."""

    image: np.ndarray
    center_xy_m: np.ndarray
    heading_rad: float
    fake: str | None = None
    out_from_world: np.ndarray | None = None
    junction: JunctionAhead | None = None


class InstructionRenderer:
    """Renders instructions from one map and route (holds them; cheap per frame)."""

    def __init__(self, map_rgb: np.ndarray, georef: Georef, route: RoutePoints,
                 config: InstructionConfig = InstructionConfig(), road_graph: RoadGraph | None = None) -> None:
        if map_rgb.ndim != 3 or map_rgb.shape[2] != 3 or map_rgb.dtype != np.uint8:
            raise NavvizError(f"map: expected (H, W, 3) uint8 RGB, got {map_rgb.shape} {map_rgb.dtype}")
        self.map_rgb, self.georef, self.route, self.config = map_rgb, georef, route, config
        self._road_mask: np.ndarray | None = None  # (H, W) uint8 of the whole map, made on the first fake
        self.graph_junctions = None if road_graph is None else GraphJunctions(
            road_graph.junctions_xy_m, tuple(road_graph.arms_rad(j) for j in road_graph.junctions))

    @classmethod
    def for_session(cls, session: Session, settings: AlignSettings | None = None,
                    config: InstructionConfig = InstructionConfig()) -> InstructionRenderer:
        """A renderer over a session's map and route (route points at ``settings.spacing_m``)."""
        rp = session_route_points(session, settings or AlignSettings())
        return cls(session.map_image, session.manifest.georef, rp, config, load_road_graph(session.folder))

    def out_from_world(self, center_xy_m: np.ndarray, heading_rad: float) -> np.ndarray:
        """(2, 3) affine: output pixel (col, row) from world (x, y) metres."""
        c = self.config
        k = c.px_per_m
        u = np.array([np.cos(heading_rad), np.sin(heading_rad)])  # forward
        n = np.array([-u[1], u[0]])  # left
        cx, cy = (c.size_px - 1) / 2.0, c.vehicle_row_frac * (c.size_px - 1)
        p = np.asarray(center_xy_m, np.float64)
        return np.array([[*(-k * n), cx + k * n @ p], [*(-k * u), cy + k * u @ p]])

    def _out_from_map(self, M_world: np.ndarray) -> np.ndarray:
        A = self.georef.world_from_map_px
        return np.concatenate([M_world[:, :2] @ A[:, :2], (M_world[:, :2] @ A[:, 2] + M_world[:, 2])[:, None]], 1)

    def _crop(self, M_world: np.ndarray) -> np.ndarray:
        s = self.config.size_px
        return cv2.warpAffine(self.map_rgb, self._out_from_map(M_world), (s, s), flags=cv2.INTER_LINEAR,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=self.config.outside_rgb)

    def road_mask(self, M_world: np.ndarray) -> np.ndarray:
        """(S, S) bool road mask of the crop with output-from-world affine ``M_world``."""
        if self._road_mask is None:
            colours = RoadColours.from_map(self.map_rgb, self.route.px)
            self._road_mask = colours.mask(self.map_rgb).astype(np.uint8)
        s = self.config.size_px
        return cv2.warpAffine(self._road_mask, self._out_from_map(M_world), (s, s), flags=cv2.INTER_NEAREST,
                              borderMode=cv2.BORDER_CONSTANT, borderValue=0) > 0

    def _route_ahead_xy(self, route_s_m: float) -> np.ndarray:
        """(k, 2) world points of the route from ``route_s_m`` to ``ahead_m`` beyond it."""
        rp = self.route
        s0 = float(np.clip(route_s_m, rp.s_m[0], rp.s_m[-1]))
        s1 = min(s0 + self.config.ahead_m, float(rp.s_m[-1]))
        a, b = np.searchsorted(rp.s_m, [s0, s1], side="right")
        s = np.concatenate([[s0], rp.s_m[a:b], [s1]])
        return np.stack([np.interp(s, rp.s_m, rp.xy_m[:, 0]), np.interp(s, rp.s_m, rp.xy_m[:, 1])], 1)

    def junction_ahead(self, M: np.ndarray, heading_rad: float, col: float, row0: float) -> JunctionAhead | None:
        """The junction a fake turn uses: on the road graph when there is one, else on the road mask."""
        k = self.config.px_per_m
        if self.graph_junctions is not None:
            return find_junction_on_graph(self.graph_junctions, M, heading_rad, col, row0, k)
        return find_junction_ahead(self.road_mask(M), col, row0, k)

    def _fake_polyline(self, M: np.ndarray, heading_rad: float, start_px: np.ndarray,
                       fake: str) -> tuple[np.ndarray, JunctionAhead | None]:
        """(3, 2) output pixels of a fake route from ``start_px`` and the junction it uses."""
        c = self.config
        size, k = c.size_px, c.px_per_m
        col = float(np.clip(start_px[0], 0, size - 1))
        row0 = float(np.clip(start_px[1], 0, size - 1))
        if fake == "straight":
            return np.array([[col, row0], [col, row0 - 2 * size]]), None
        junction = self.junction_ahead(M, heading_rad, col, row0)
        turn_row = junction.row if junction is not None else row0 - c.default_turn_m * k
        turn_row = max(turn_row, 0.08 * size)  # a junction centre beyond the top edge: turn in view
        side = -1.0 if fake == "left" else 1.0
        pts = np.array([[col, row0], [col, turn_row], [col + side * 2 * size, turn_row]])
        return pts, junction

    def render(self, center_xy_m: np.ndarray, heading_rad: float, route_s_m: float,
               fake: str | None = None) -> Instruction:
        """The instruction of a crop at ``center_xy_m`` turned to ``heading_rad``, the route
        drawn from arc length ``route_s_m`` on (or the ``fake`` route from the same point)."""
        if fake is not None and fake not in DIRECTIONS:
            raise NavvizError(f"unknown fake instruction {fake!r}; choose one of {', '.join(DIRECTIONS)}")
        c = self.config
        M = self.out_from_world(center_xy_m, heading_rad)
        img = self._crop(M)
        whole = c.style == "whole"
        route_xy = self.route.xy_m if whole else self._route_ahead_xy(route_s_m)
        route_px = route_xy @ M[:, :2].T + M[:, 2]
        junction = None
        shift = 4  # sub-pixel drawing: coordinates in 1/16 px
        if fake is not None:
            # a fake starts at the vehicle marker in the whole style (no aligned point), else at the aligned point
            start = M @ np.array([*center_xy_m, 1.0]) if whole else route_px[0]
            route_px, junction = self._fake_polyline(M, heading_rad, start, fake)
        pts = np.round(route_px * (1 << shift)).astype(np.int32)
        cv2.polylines(img, [pts], False, c.route_rgb, c.route_width_px, cv2.LINE_AA, shift)
        if whole and fake is None:
            self._draw_ends(img, route_px[0], route_px[-1], shift)
        if c.vehicle_radius_px > 0:
            centre = np.round(M @ np.array([*center_xy_m, 1.0]) * (1 << shift)).astype(np.int32)
            cv2.circle(img, (int(centre[0]), int(centre[1])), c.vehicle_radius_px << shift, c.vehicle_rgb, -1,
                       cv2.LINE_AA, shift)
        return Instruction(img, np.asarray(center_xy_m, np.float64).copy(), float(heading_rad), fake, M, junction)


    def _draw_ends(self, img: np.ndarray, start_px: np.ndarray, goal_px: np.ndarray, shift: int) -> None:
        """Start (filled circle) and goal (dark dot in a white ring) marks, where in view."""
        r = max(3, int(round(1.2 * self.config.px_per_m)))
        for p, rgb, ring in ((start_px, self.config.start_rgb, False), (goal_px, self.config.goal_rgb, True)):
            c = tuple(int(v) for v in np.round(p * (1 << shift)))
            if ring:
                cv2.circle(img, c, (r + 2) << shift, (255, 255, 255), -1, cv2.LINE_AA, shift)
            cv2.circle(img, c, r << shift, rgb, -1, cv2.LINE_AA, shift)


def render_instruction(map_rgb: np.ndarray, georef: Georef, route: RoutePoints, center_xy_m: np.ndarray,
                       heading_rad: float, route_s_m: float, config: InstructionConfig = InstructionConfig(),
                       fake: str | None = None) -> Instruction:
    """One instruction (see ``InstructionRenderer.render``; reuse a renderer in loops)."""
    return InstructionRenderer(map_rgb, georef, route, config).render(center_xy_m, heading_rad, route_s_m, fake)


def apply_offset(center_xy_m: np.ndarray, heading_rad: float, offset: Offset | None) -> tuple[np.ndarray, float]:
    """Crop centre and heading after a localization error given relative to the heading."""
    p = np.asarray(center_xy_m, np.float64)
    if offset is None:
        return p, float(heading_rad)
    u = np.array([np.cos(heading_rad), np.sin(heading_rad)])
    n = np.array([-u[1], u[0]])
    return p + offset.longitudinal_m * u + offset.lateral_m * n, float(heading_rad + offset.yaw_rad)


def frame_instruction(session: Session, alignment: Alignment, frame: int,
                      config: InstructionConfig = InstructionConfig(), source: str = "pose",
                      offset: Offset | None = None, fake: str | None = None,
                      renderer: InstructionRenderer | None = None) -> Instruction:
    """The instruction of ``frame`` under a localization condition.

    ``source`` "pose" / "gps": the crop at the precise pose or the (interpolated) GPS fix plus
    ``offset``. In the ``ahead`` style it is turned to the aligned route heading and the route
    drawn from the aligned arc length (legacy). In the ``whole`` style it is turned to the
    vehicle's yaw ("pose") or the GPS track's heading ("gps") plus the offset's yaw (the pose the condition gives) and the whole route is
    drawn: the route does not move with the offset. ``source`` "gps_only": the crop at the
    latest GPS fix, turned to the GPS track's heading (``navviz.route.localize``); the whole
    route, or (ahead style) the route from the route point nearest the fix: no precise pose
    and no alignment (``offset`` is refused).
    Pass a ``renderer`` (``InstructionRenderer.for_session``) when rendering many frames or
    fakes (it keeps the map's road mask); ``config`` is then the renderer's own."""
    if not 0 <= frame < alignment.num_frames:
        raise NavvizError(f"frame {frame} outside 0..{alignment.num_frames - 1}")
    if source not in SOURCES:
        raise NavvizError(f"source must be one of {', '.join(SOURCES)}, got {source!r}")
    if renderer is None:
        renderer = InstructionRenderer.for_session(session, alignment.settings, config)
    if source == "gps_only":
        from navviz.route.localize import gps_only_pose, nearest_route_s

        if offset is not None and offset != Offset():
            raise NavvizError("the gps_only condition takes no offset (the GPS fix is the error)")
        xy, heading = gps_only_pose(session, frame, renderer.route)
        # ahead style: the route from the route point nearest the fix (no alignment)
        s = float("nan") if renderer.config.style == "whole" else nearest_route_s(renderer.route, xy, heading)
        return renderer.render(xy, heading, s, fake)
    frames = np.array([frame])
    pose = session.pose_at_frames(frames)[0]
    xy = pose[:2] if source == "pose" else session.gps_at_frames(frames)[0]
    if renderer.config.style == "whole":
        if source == "gps":
            from navviz.route.localize import gps_only_pose

            yaw = gps_only_pose(session, frame, renderer.route)[1]
        else:
            yaw = float(pose[3])
        centre, heading = apply_offset(xy, yaw, offset)
        return renderer.render(centre, heading, float("nan"), fake)
    centre, heading = apply_offset(xy, float(alignment.heading_rad[frame]), offset)
    return renderer.render(centre, heading, float(alignment.s_m[frame]), fake)
