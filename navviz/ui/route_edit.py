"""The route editor's state and actions: the drawn route as world points being edited.

``RouteDraft`` holds the points (world ENU metres), the selected point, undo / redo
stacks of point arrays and the route file revision the edit started from. ``click`` adds,
inserts, selects, moves or deletes a point per the mode, snapped to the road graph where
the map has one. ``save`` writes the route through ``navviz.route.drawn`` (atomic, with
history, a save from another tab in between is a conflict and nothing is written) and
re-aligns the drive at once, carrying the alignment editor's pins that still fit.
Nothing here imports viser: the panel (``panels/route_editor.py``) calls these.
"""

from __future__ import annotations

import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from navviz.errors import MapError, NavvizError
from navviz.maps.roadgraph import RoadGraph, load_road_graph
from navviz.maps.routefile import straight_runs
from navviz.maps.routeio import route_xy_from_file
from navviz.route import current_revision, save_alignment, session_route_points
from navviz.route.align import AlignSettings, Pin
from navviz.route.drawn import Realigned, drawn_route_from_world, realign, route_revision, save_route
from navviz.session import Session

MODES: tuple[str, ...] = ("add at end", "insert", "select", "move selected", "delete nearest")
SNAP_M = 15.0  # a click snaps to the nearest road centre line within this distance


@dataclass
class RouteDraft:
    """The route being edited (see the module doc)."""

    points_xy_m: np.ndarray  # (K, 2) float64 world metres, driving order
    revision: int  # route file revision the draft started from
    graph: RoadGraph | None = None
    selected: int | None = None
    undo: list = field(default_factory=list)
    redo: list = field(default_factory=list)
    dirty: bool = False
    message: str = ""
    dropped: tuple[Pin, ...] = ()
    enabled: bool = False  # clicks on the ground edit the route (instead of the alignment)
    mode: str = "add at end"
    snap: bool = True
    version: int = 0  # bumped on every change (the panel redraws on it)

    @classmethod
    def of_session(cls, session: Session) -> RouteDraft:
        xy = session.manifest.georef.px_to_world(session.route.points_px)
        return cls(xy, route_revision(session.folder), load_road_graph(session.folder))

    def snapped(self, xy_m: np.ndarray) -> np.ndarray:
        """``xy_m (2,)`` moved onto the nearest road centre line when snapping and one is near."""
        xy = np.asarray(xy_m, np.float64).reshape(2)
        if not self.snap or self.graph is None:
            return xy
        q, d = self.graph.nearest_on_roads(xy[None])
        return q[0] if d[0] <= SNAP_M else xy

    def _change(self, points: np.ndarray, message: str, selected: int | None) -> None:
        self.undo.append(self.points_xy_m.copy())
        self.redo.clear()
        self.points_xy_m, self.selected, self.message = points, selected, message
        self.dirty, self.version = True, self.version + 1

    def nearest_point(self, xy: np.ndarray) -> int | None:
        if not len(self.points_xy_m):
            return None
        return int(np.argmin(np.linalg.norm(self.points_xy_m - xy, axis=1)))

    def nearest_segment(self, xy: np.ndarray) -> int:
        """Index k of the segment (k, k + 1) nearest ``xy``."""
        a, b = self.points_xy_m[:-1], self.points_xy_m[1:]
        d = b - a
        t = np.clip(((xy - a) * d).sum(1) / np.maximum((d**2).sum(1), 1e-12), 0, 1)
        return int(np.argmin(np.linalg.norm(a + t[:, None] * d - xy, axis=1)))

    def click(self, xy_world_m: np.ndarray) -> str:
        """Apply the current mode at a clicked world point; returns what happened."""
        raw = np.asarray(xy_world_m, np.float64).reshape(2)
        xy = self.snapped(raw)
        pts, k = self.points_xy_m, self.nearest_point(raw)
        snap = " (snapped to a road)" if np.linalg.norm(xy - raw) > 1e-6 else ""
        if self.mode == "add at end" or (self.mode == "insert" and len(pts) < 2):
            self._change(np.vstack([pts, xy]), f"added point {len(pts)}{snap}", len(pts))
        elif self.mode == "insert":
            s = self.nearest_segment(raw)
            self._change(np.insert(pts, s + 1, xy, axis=0), f"inserted point {s + 1}{snap}", s + 1)
        elif self.mode == "select" or (self.mode == "move selected" and self.selected is None):
            self.selected, self.message, self.version = k, f"selected point {k}", self.version + 1
        elif self.mode == "move selected" and self.selected is not None:  # (None: handled above)
            j = int(min(self.selected, len(pts) - 1))
            moved = pts.copy()
            moved[j] = xy
            self._change(moved, f"moved point {j}{snap}", j)
        elif self.mode == "delete nearest" and k is not None:
            self._change(np.delete(pts, k, axis=0), f"deleted point {k}", None)
        return self.message

    def step_back(self, forward: bool = False) -> None:
        """Undo (or redo, ``forward``) the last change of the points."""
        src, dst = (self.redo, self.undo) if forward else (self.undo, self.redo)
        if not src:
            return
        dst.append(self.points_xy_m.copy())
        self.points_xy_m = src.pop()
        self.selected = None if self.selected is None else min(self.selected, len(self.points_xy_m) - 1)
        self.message, self.dirty, self.version = ("redo" if forward else "undo"), True, self.version + 1

    def heading_text(self) -> str:
        """The heading labels the draft would get, one line each (degrees, compass)."""
        if len(self.points_xy_m) < 2:
            return "heading labels: none (fewer than 2 points)"
        labs = straight_runs(self.points_xy_m)
        parts = [f"{h.start}–{h.end}: {compass(h.heading_rad)}" for h in labs]
        return "heading labels: " + (", ".join(parts) if parts else "none (no straight run of 25 m)")

    def import_file(self, name: str, content: bytes, session: Session) -> str:
        """Replace the points with a GPX / GeoJSON / CSV route (unsaved until Save)."""
        suffix = Path(name).suffix.lower()
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / f"upload{suffix}"
            path.write_bytes(content)
            try:
                xy = route_xy_from_file(path, session.manifest.georef.origin_lat_lon)
                drawn_route_from_world(xy, session.manifest.georef, session.map_image.shape[:2], name)
            except NavvizError as exc:  # name the uploaded file, not the temporary copy
                raise MapError(name, str(exc).removeprefix(f"{path}: ").replace(str(path), name)) from None
        self._change(np.asarray(xy, np.float64), f"imported {len(xy)} points from {name} (not saved yet)", None)
        return self.message


def compass(heading_rad: float) -> str:
    """ENU heading (CCW from east) as a compass bearing, e.g. ``87° (E)``."""
    bearing = (90.0 - np.degrees(heading_rad)) % 360.0
    names = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")
    return f"{bearing:.0f}° ({names[int((bearing + 22.5) // 45) % 8]})"


@dataclass(frozen=True)
class Saved:
    """What a save did: the route revision, the alignment revision and the re-alignment."""

    route_revision: int
    alignment_revision: int
    realigned: Realigned


def save(draft: RouteDraft, session: Session, pins: tuple[Pin, ...], settings: AlignSettings) -> Saved:
    """Save the draft as the session's route and re-align (see the module doc).

    Raises RouteConflict (nothing written) when the route was saved elsewhere since the draft
    started, MapError for a route of < 2 points or outside the map. The alignment follows
    the new route, so it is saved as the next revision whatever it was (the old one stays in
    the alignment history).
    """
    route = drawn_route_from_world(draft.points_xy_m, session.manifest.georef, session.map_image.shape[:2],
                                   session.folder / "route" / "route.json")
    old_route = session_route_points(session, settings)
    rev = save_route(session.folder, route, draft.revision, source="web route editor")
    r = realign(session.folder, tuple(pins), old_route, settings)
    al_rev = save_alignment(session.folder, r.alignment, expected_revision=current_revision(session.folder))
    draft.revision, draft.dirty, draft.dropped = rev, False, r.dropped
    draft.undo.clear()
    draft.redo.clear()
    draft.version += 1
    dropped = ", ".join(f"{p.frame}→{p.route_index}" for p in r.dropped)
    draft.message = (f"saved route revision {rev}; re-aligned (alignment revision {al_rev}), pins kept "
                     f"{len(r.kept)}" + (f", dropped {len(r.dropped)}: {dropped}" if r.dropped else ""))
    return Saved(rev, al_rev, r)


def alignment_json(session: Session) -> bytes:
    """The session's alignment file as saved (for the download button)."""
    path = session.folder / "alignment.json"
    return path.read_bytes() if path.is_file() else json.dumps({"error": "no alignment saved yet"}).encode()
