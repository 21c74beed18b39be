"""The drawn route as the user changes it: built from world points, saved with history, re-aligned.

``route/route.json`` keeps the route in map pixels (``DrawnRoute``) plus a revision number.
A save is atomic (temporary file + rename), copied to ``route.history/rev_NNNNNN.json``,
and optimistic: ``save_route(folder, route, expected_revision)`` raises ``RouteConflict``
when another tab or process saved since that revision was read, and writes nothing. A new
route makes the alignment stale: ``realign`` solves it again, keeping the hand pins whose
route point still has a counterpart on the new route (within ``tol_m``), and returns the
pins it had to drop so the caller can list them.
"""

from __future__ import annotations

import fcntl
import json
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navviz.errors import MapError, NavvizError, SessionError
from navviz.maps.routefile import straight_runs
from navviz.route.align import Alignment, AlignSettings, Pin, align_session, session_route_points
from navviz.route.points import RoutePoints
from navviz.session import DrawnRoute, Georef, Session, atomic_write_bytes
from navviz.session import layout as L

HISTORY_DIR = "route.history"
LOCK_FILE = ".route.lock"


class RouteConflict(NavvizError):
    """The route file changed since the caller read it (someone else saved)."""

    def __init__(self, path: Path, expected: int, found: int) -> None:
        self.expected, self.found = expected, found
        super().__init__(f"{path}: revision is {found}, expected {expected}; reload and redo the edit")


def drawn_route_from_world(xy_m: np.ndarray, georef: Georef, map_hw: tuple[int, int], source: Path | str) -> DrawnRoute:
    """A drawn route through world points ``xy_m (K, 2)``; raises MapError naming ``source``
    for fewer than 2 distinct points, non-finite values or points outside the map."""
    xy = np.asarray(xy_m, np.float64).reshape(-1, 2)
    if not np.all(np.isfinite(xy)):
        raise MapError(source, "the route has NaN or infinite coordinates")
    keep = np.concatenate([[True], np.linalg.norm(np.diff(xy, axis=0), axis=1) > 0.05]) if len(xy) else np.zeros(0, bool)
    xy = xy[keep]
    if len(xy) < 2:
        raise MapError(source, f"a route needs at least 2 distinct points, got {len(xy)}")
    px = georef.world_to_px(xy)
    h, w = map_hw
    out = (px[:, 0] < 0) | (px[:, 1] < 0) | (px[:, 0] > w) | (px[:, 1] > h)
    if out.any():
        raise MapError(source, f"{int(out.sum())} of {len(xy)} route points lie outside the map "
                       f"({w} x {h} px, {w * georef.metres_per_px:.0f} x {h * georef.metres_per_px:.0f} m); "
                       "wrong file, or a map that does not cover the route?")
    return DrawnRoute(px, straight_runs(xy))


def _history_path(folder: Path, revision: int) -> Path:
    return folder / HISTORY_DIR / f"rev_{revision:06d}.json"


def route_history(folder: Path | str) -> list[int]:
    """Revisions kept in the route history, oldest first."""
    h = Path(folder) / HISTORY_DIR
    return sorted(int(p.stem[4:]) for p in h.glob("rev_*.json") if p.stem[4:].isdigit()) if h.is_dir() else []


def route_revision(folder: Path | str) -> int:
    """Revision of ``route/route.json`` (0 for a route never saved through here)."""
    path = Path(folder) / L.ROUTE
    if not path.is_file():
        return 0
    try:
        return int(json.loads(path.read_bytes()).get("revision", 0))
    except (json.JSONDecodeError, UnicodeDecodeError, ValueError, TypeError, AttributeError) as exc:
        raise SessionError(path, f"malformed route ({exc!r}); it was left as it is") from None


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    with open(folder / LOCK_FILE, "a+b") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


def save_route(folder: Path | str, route: DrawnRoute, expected_revision: int, source: str = "") -> int:
    """Save ``route`` as the next revision (atomic, history kept); returns the revision.
    Raises RouteConflict, writing nothing, when the file's revision is not ``expected_revision``."""
    folder = Path(folder)
    if not (folder / L.MANIFEST).is_file():
        raise SessionError(folder, "not a session folder")
    with _locked(folder):
        found = route_revision(folder)
        if found != expected_revision:
            raise RouteConflict(folder / L.ROUTE, expected_revision, found)
        if found == 0 and (folder / L.ROUTE).is_file() and not route_history(folder):
            atomic_write_bytes(_history_path(folder, 0), (folder / L.ROUTE).read_bytes())  # the original
        revision = max([found, *route_history(folder)]) + 1
        data = json.dumps({**route.to_dict(), "revision": revision, "previous": found, "source": source,
                           "saved_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}).encode()
        atomic_write_bytes(_history_path(folder, revision), data)
        atomic_write_bytes(folder / L.ROUTE, data)
        return revision


def load_route_revision(folder: Path | str, revision: int) -> DrawnRoute:
    """One revision of the route from the history."""
    path = _history_path(Path(folder), revision)
    try:
        return DrawnRoute.from_dict(json.loads(path.read_bytes()))
    except FileNotFoundError:
        raise SessionError(path, f"no route revision {revision} in the history") from None
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as exc:
        raise SessionError(path, f"malformed route ({exc!r})") from None


@dataclass(frozen=True)
class Realigned:
    """The alignment on the new route, the pins carried over and the pins dropped."""

    alignment: Alignment
    kept: tuple[Pin, ...]
    dropped: tuple[Pin, ...]


def carry_pins(pins: tuple[Pin, ...], old: RoutePoints, new: RoutePoints, tol_m: float = 4.0) -> tuple[list[Pin], list[Pin]]:
    """Pins moved to the new route point nearest their old one's position (kept when within
    ``tol_m``); a pin that would then go backwards along the route is dropped too."""
    kept: list[Pin] = []
    dropped: list[Pin] = []
    for p in sorted(pins):
        if p.route_index >= len(old):
            dropped.append(p)
            continue
        d = np.linalg.norm(new.xy_m - old.xy_m[p.route_index], axis=1)
        j = int(np.argmin(d))
        backwards = p.kind == "pin" and bool(kept) and j < kept[-1].route_index  # a break starts a new piece
        if d[j] > tol_m or backwards:
            dropped.append(p)
        else:
            kept.append(Pin(p.frame, j, p.kind))
    return kept, dropped


def realign(folder: Path | str, old_pins: tuple[Pin, ...], old_route: RoutePoints,
            settings: AlignSettings | None = None) -> Realigned:
    """Solve the alignment of the session's (new) route again, carrying over ``old_pins``."""
    settings = settings or AlignSettings()
    session = Session.open(folder)
    new_route = session_route_points(session, settings)
    kept, dropped = carry_pins(old_pins, old_route, new_route)
    return Realigned(align_session(session, tuple(kept), settings), tuple(kept), tuple(dropped))
