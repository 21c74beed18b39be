"""DTW alignment of a driven trajectory T_r to the route points R_d, with hand pins.

``Aligner`` holds one trajectory and one route and caches the exact DTW of every block
between pins, so adding, moving or removing a pin re-solves only the blocks it touches
(the UI keeps one Aligner per session). ``align`` and ``align_session`` are one-shot
wrappers.

Pins: ``Pin(frame, route_index, "pin")`` forces frame i to match route point j and only j
(the warping path crosses row i at the single cell (i, j)); the blocks before and after
are independent DTW problems whose windows touch (i, j). ``Pin(..., "break")`` also starts
a new, independent piece of the drive at frame i (the drive or the route revisits a
stretch): the piece before it ends freely, the piece after it starts at route point j.
After DTW each frame is projected onto the route segments next to its matched points,
giving a continuous arc length ``s_m``, position and heading.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numba
import numpy as np

from navviz.errors import NavvizError
from navviz.route.blocks import Block as _Block
from navviz.route.blocks import BlockSolver
from navviz.route.dtw import nearest_distance
from navviz.route.points import RoutePoints, route_points

PinKind = Literal["pin", "break"]
if TYPE_CHECKING:
    from navviz.session import Session



@dataclass(frozen=True, order=True)
class Pin:
    """A hand correspondence: trajectory frame ``frame`` -> route point ``route_index``."""

    frame: int
    route_index: int
    kind: PinKind = "pin"

    def __post_init__(self) -> None:
        if self.kind not in ("pin", "break"):
            raise NavvizError(f"pin kind must be 'pin' or 'break', got {self.kind!r}")
        if self.frame < 0 or self.route_index < 0:
            raise NavvizError(f"pin {self.frame}:{self.route_index}: negative index")

    def to_dict(self) -> dict:
        return {"frame": int(self.frame), "route_index": int(self.route_index), "kind": self.kind}

    @classmethod
    def from_dict(cls, d: dict) -> Pin:
        return cls(int(d["frame"]), int(d["route_index"]), d.get("kind", "pin"))


MIN_SPACING_M, MAX_SPACING_M = 0.05, 1000.0  # route point spacing bounds (finer only costs memory)


@dataclass(frozen=True)
class AlignSettings:
    """Solver settings of the route stage (stored with every alignment)."""

    spacing_m: float = 2.0  # route point spacing along the drawn route, metres
    free_start: bool = True  # the recording may start anywhere along the route
    free_end: bool = True  # the recording may end anywhere along the route
    source: Literal["pose", "gps"] = "pose"  # trajectory T_r: precise poses or GPS fixes
    max_cells: int = 120_000_000  # cap on DTW cells kept (1 byte each) per block

    def __post_init__(self) -> None:
        if not MIN_SPACING_M <= self.spacing_m <= MAX_SPACING_M:
            raise NavvizError(f"spacing_m must be within {MIN_SPACING_M:g}..{MAX_SPACING_M:g} m, got {self.spacing_m}")
        if self.source not in ("pose", "gps"):
            raise NavvizError(f"source must be 'pose' or 'gps', got {self.source!r}")
        if self.max_cells < 1000:
            raise NavvizError(f"max_cells must be >= 1000, got {self.max_cells}")

    def to_dict(self) -> dict:
        return {"spacing_m": self.spacing_m, "free_start": self.free_start, "free_end": self.free_end,
                "source": self.source, "max_cells": self.max_cells}

    @classmethod
    def from_dict(cls, d: dict) -> AlignSettings:
        return cls(float(d["spacing_m"]), bool(d["free_start"]), bool(d["free_end"]), d["source"],
                   int(d.get("max_cells", 120_000_000)))


@dataclass(frozen=True)
class Alignment:
    """Per-frame result of the alignment (N frames).

    route_index: (N,) int64 matched route point; s_m: (N,) float64 continuous arc length
    along the route; heading_rad: (N,) route heading there; xy_m: (N, 2) the projected
    route position; cost_m: the DTW cost (sum of matched distances, metres).
    """

    route_index: np.ndarray
    s_m: np.ndarray
    heading_rad: np.ndarray
    xy_m: np.ndarray
    pins: tuple[Pin, ...] = ()
    settings: AlignSettings = field(default_factory=AlignSettings)
    cost_m: float = 0.0

    @property
    def num_frames(self) -> int:
        return len(self.s_m)


def _piece_blocks(f0: int, f1: int, m: int, pins: list[Pin], first: bool, last: bool,
                  settings: AlignSettings) -> list[_Block]:
    """Blocks of frames [f0, f1) between ``pins`` (sorted, inside the piece)."""
    blocks: list[_Block] = []
    if not pins:
        start = (0, m - 1) if (settings.free_start or not first) else (0, 0)
        end = (0, m - 1) if (settings.free_end or not last) else (m - 1, m - 1)
        return [_Block(f0, f1, 0, m - 1, start, end)]
    p = pins[0]
    if p.frame > f0:
        start = (0, p.route_index) if (settings.free_start or not first) else (0, 0)
        blocks.append(_Block(f0, p.frame, 0, p.route_index, start, (max(p.route_index - 1, 0), p.route_index)))
    for a, b in zip(pins[:-1], pins[1:]):
        ja, jb = a.route_index, b.route_index
        if b.frame == a.frame + 1:
            if jb - ja not in (0, 1):
                raise NavvizError(f"pins {a.frame}:{ja} and {b.frame}:{jb}: adjacent frames may only "
                                  "advance 0 or 1 route point")
            continue
        blocks.append(_Block(a.frame + 1, b.frame, ja, jb, (ja, min(ja + 1, jb)), (max(jb - 1, ja), jb)))
    p = pins[-1]
    if p.frame + 1 < f1:
        j = p.route_index
        end = (j, m - 1) if (settings.free_end or not last) else (m - 1, m - 1)
        blocks.append(_Block(p.frame + 1, f1, j, m - 1, (j, min(j + 1, m - 1)), end))
    return blocks


def plan_blocks(n: int, m: int, pins: tuple[Pin, ...], settings: AlignSettings) -> tuple[list[_Block], list[Pin]]:
    """Split frames 0..n-1 into independent DTW blocks; returns them and the pins that hold."""
    pins = tuple(sorted(pins))
    for p in pins:
        if p.frame >= n or p.route_index >= m:
            raise NavvizError(f"pin {p.frame}:{p.route_index}: outside {n} frames x {m} route points")
    frames = [p.frame for p in pins]
    if len(set(frames)) != len(frames):
        raise NavvizError(f"two pins on one frame: {sorted(f for f in frames if frames.count(f) > 1)}")
    cuts = [0] + [p.frame for p in pins if p.kind == "break" and p.frame > 0] + [n]
    blocks: list[_Block] = []
    for k, (f0, f1) in enumerate(zip(cuts[:-1], cuts[1:])):
        inside = [p for p in pins if f0 <= p.frame < f1]
        for a, b in zip(inside[:-1], inside[1:]):
            if b.route_index < a.route_index:
                raise NavvizError(f"pins {a.frame}:{a.route_index} and {b.frame}:{b.route_index} go "
                                  "backwards along the route; make the later one a break pin")
        blocks += _piece_blocks(f0, f1, m, inside, k == 0, k == len(cuts) - 2, settings)
    return blocks, list(pins)


@numba.njit(cache=True, nogil=True)
def _project(traj, pts, s, heading, col_lo, col_hi, frames, out_s, out_xy, out_h, out_idx):  # noqa: ANN001, ANN202
    """Project ``frames`` onto the route segments next to their matched route points."""
    m = pts.shape[0]
    for i in frames:
        lo, hi = col_lo[i], col_hi[i]
        best, bj = np.inf, lo
        for j in range(lo, hi + 1):
            d = (traj[i, 0] - pts[j, 0]) ** 2 + (traj[i, 1] - pts[j, 1]) ** 2
            if d < best:
                best, bj = d, j
        out_idx[i] = bj
        best = np.inf
        if m == 1:
            out_s[i], out_xy[i, 0], out_xy[i, 1], out_h[i] = s[0], pts[0, 0], pts[0, 1], heading[0]
            continue
        for k in range(max(lo - 1, 0), min(hi, m - 2) + 1):
            ex, ey = pts[k + 1, 0] - pts[k, 0], pts[k + 1, 1] - pts[k, 1]
            ll = ex * ex + ey * ey
            t = 0.0 if ll <= 0 else ((traj[i, 0] - pts[k, 0]) * ex + (traj[i, 1] - pts[k, 1]) * ey) / ll
            t = min(max(t, 0.0), 1.0)
            px, py = pts[k, 0] + t * ex, pts[k, 1] + t * ey
            d = (traj[i, 0] - px) ** 2 + (traj[i, 1] - py) ** 2
            if d < best:
                best = d
                out_s[i] = s[k] + t * (s[k + 1] - s[k])
                out_xy[i, 0], out_xy[i, 1] = px, py
                dh = (heading[k + 1] - heading[k] + np.pi) % (2 * np.pi) - np.pi
                out_h[i] = (heading[k] + t * dh + np.pi) % (2 * np.pi) - np.pi


class Aligner:
    """Incremental aligner: pins change, ``solve()`` re-solves only the blocks that changed.

    After each ``solve``: ``changed_frames`` (k,) int64 frames whose matched route point
    changed since the previous solve (all frames the first time); ``resolved_frames``, how
    many frames were in blocks solved by a new DP, and ``derived_frames``, in blocks answered
    from a stored pass (see ``navviz.route.blocks``).
    """

    def __init__(self, trajectory_xy_m: np.ndarray, route: RoutePoints, settings: AlignSettings = AlignSettings(),
                 pins: tuple[Pin, ...] = ()) -> None:
        traj = np.ascontiguousarray(trajectory_xy_m, dtype=np.float64)
        if traj.ndim != 2 or traj.shape[1] != 2 or len(traj) < 1 or not np.all(np.isfinite(traj)):
            raise NavvizError(f"trajectory: expected finite (N >= 1, 2) metres, got {traj.shape}")
        self.trajectory_xy_m = traj
        self.route = route
        self.settings = settings
        self._pins: dict[int, Pin] = {}
        self._last: Alignment | None = None
        # nearest distances over the whole problem: lower bounds for every block's rows and
        # columns, computed once
        row_min, col_min = nearest_distance(traj, route.xy_m), nearest_distance(route.xy_m, traj)
        self._solver = BlockSolver(traj, np.ascontiguousarray(route.xy_m, np.float64), row_min, col_min,
                                   settings.max_cells)
        self.changed_frames = np.arange(0)
        self.resolved_frames = 0
        self.derived_frames = 0
        n = len(traj)
        # the last solve's per-frame path and projection: only frames whose matched route
        # points change are projected again
        self._cols = np.full((2, n), -1, np.int64)
        self._proj = (np.empty(n), np.empty((n, 2)), np.empty(n), np.empty(n, np.int64))
        self.set_pins(pins)

    @property
    def pins(self) -> tuple[Pin, ...]:
        return tuple(sorted(self._pins.values()))

    def set_pins(self, pins: tuple[Pin, ...] | list[Pin]) -> None:
        new = {p.frame: p for p in pins}
        plan_blocks(len(self.trajectory_xy_m), len(self.route), tuple(new.values()), self.settings)
        self._pins = new

    def add_pin(self, pin: Pin) -> None:
        """Add a pin (replacing any pin on the same frame); raises NavvizError if it conflicts."""
        self.set_pins([p for f, p in self._pins.items() if f != pin.frame] + [pin])

    def remove_pin(self, frame: int) -> None:
        self.set_pins([p for f, p in self._pins.items() if f != frame])

    def solve(self) -> Alignment:
        """The exact alignment under the current pins."""
        n, rp = len(self.trajectory_xy_m), self.route
        blocks, pins = plan_blocks(n, len(rp), self.pins, self.settings)
        col_lo, col_hi = np.empty(n, np.int64), np.empty(n, np.int64)
        self.resolved_frames = self.derived_frames = 0
        cost = 0.0
        for b in blocks:
            r = self._solver.solve(b)
            col_lo[b.r0:b.r1], col_hi[b.r0:b.r1] = r.col_lo, r.col_hi
            cost += r.cost
            if r.how == "dp":
                self.resolved_frames += b.r1 - b.r0
            elif r.how == "store":
                self.derived_frames += b.r1 - b.r0
        for p in pins:
            col_lo[p.frame] = col_hi[p.frame] = p.route_index
            cost += float(np.linalg.norm(self.trajectory_xy_m[p.frame] - rp.xy_m[p.route_index]))
        self._solver.keep_only(set(blocks))
        s, xy, h, idx = self._proj
        old_idx = idx.copy()
        moved = np.flatnonzero((col_lo != self._cols[0]) | (col_hi != self._cols[1]))
        _project(self.trajectory_xy_m, rp.xy_m, rp.s_m, rp.heading_rad, col_lo, col_hi, moved, s, xy, h, idx)
        self._cols = np.stack([col_lo, col_hi])
        out = Alignment(idx.copy(), s.copy(), h.copy(), xy.copy(), tuple(pins), self.settings, cost)
        self.changed_frames = np.arange(n) if self._last is None else np.flatnonzero(old_idx != idx)
        self._last = out
        return out


def align(trajectory_xy_m: np.ndarray, route: RoutePoints, pins: tuple[Pin, ...] = (),
          settings: AlignSettings = AlignSettings()) -> Alignment:
    """Exact DTW alignment of ``trajectory_xy_m: (N, 2)`` world metres to ``route``."""
    return Aligner(trajectory_xy_m, route, settings, tuple(pins)).solve()


def session_trajectory(session: Session, source: str = "pose") -> np.ndarray:
    """The trajectory T_r of a session at its frame stamps: (N, 2) float64 world metres."""
    if source == "gps":
        return session.gps_at_frames()
    return session.pose_at_frames()[:, :2]


def session_route_points(session: Session, settings: AlignSettings = AlignSettings()) -> RoutePoints:
    """The route points of a session's drawn route at ``settings.spacing_m``."""
    return route_points(session.route, session.manifest.georef, settings.spacing_m)


def session_aligner(session: Session, settings: AlignSettings = AlignSettings(),
                    pins: tuple[Pin, ...] = ()) -> Aligner:
    """An Aligner over a session's trajectory and route (what the UI holds)."""
    return Aligner(session_trajectory(session, settings.source), session_route_points(session, settings),
                   settings, tuple(pins))


def align_session(session: Session, pins: tuple[Pin, ...] = (),
                  settings: AlignSettings = AlignSettings()) -> Alignment:
    """Align a ``navviz.session.Session`` (its poses or GPS) to its drawn route."""
    return session_aligner(session, settings, pins).solve()
