"""The alignment file of a session: atomic saves, a revision number, history and undo.

``alignment.json`` holds the result, the pins, the solver settings and a revision number.
Every save is written to a temporary file, fsynced and renamed over the old one (all or
nothing), and a copy goes to ``alignment.history/rev_NNNNNN.json`` so an edit can be
undone. Saves are optimistic: ``save_alignment(folder, alignment, expected_revision)``
raises ``AlignmentConflict`` when someone else saved since that revision was read (two
browser tabs). A corrupt file raises ``SessionError`` naming it and is never overwritten
by a read.
"""

from __future__ import annotations

import fcntl
import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np

from navviz.errors import NavvizError, SessionError
from navviz.route.align import Alignment, AlignSettings, Pin
from navviz.session import Session, atomic_write_bytes
from navviz.session import layout as L
from navviz.session.stale import clear_alignment_stale, stale_reasons

SCHEMA = "navviz.alignment"
SCHEMA_VERSION = 1
HISTORY_DIR = "alignment.history"
LOCK_FILE = ".alignment.lock"


class AlignmentConflict(NavvizError):
    """The alignment file changed since the caller read it (someone else saved)."""

    def __init__(self, path: Path, expected: int, found: int) -> None:
        self.expected, self.found = expected, found
        super().__init__(f"{path}: revision is {found}, expected {expected}; reload and redo the edit")


def _to_dict(al: Alignment, revision: int, previous: int) -> dict[str, Any]:
    return {
        "schema": SCHEMA, "schema_version": SCHEMA_VERSION, "revision": revision, "previous": previous,
        "saved_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "settings": al.settings.to_dict(), "pins": [p.to_dict() for p in al.pins],
        "num_frames": al.num_frames, "cost_m": round(float(al.cost_m), 4),
        "result": {
            "route_index": al.route_index.astype(int).tolist(),
            "s_m": np.round(al.s_m, 4).tolist(),
            "heading_rad": np.round(al.heading_rad, 6).tolist(),
            "xy_m": np.round(al.xy_m, 4).tolist(),
        },
    }


def _from_dict(d: dict[str, Any]) -> tuple[Alignment, int, int]:
    """Parse a file's JSON; raises ValueError / KeyError / TypeError on malformed content."""
    if d.get("schema") != SCHEMA or int(d["schema_version"]) != SCHEMA_VERSION:
        raise ValueError(f"not a {SCHEMA} v{SCHEMA_VERSION} file")
    r = d["result"]
    n = int(d["num_frames"])
    al = Alignment(
        route_index=np.asarray(r["route_index"], np.int64), s_m=np.asarray(r["s_m"], np.float64),
        heading_rad=np.asarray(r["heading_rad"], np.float64), xy_m=np.asarray(r["xy_m"], np.float64).reshape(-1, 2),
        pins=tuple(Pin.from_dict(p) for p in d["pins"]), settings=AlignSettings.from_dict(d["settings"]),
        cost_m=float(d["cost_m"]),
    )
    for name in ("route_index", "s_m", "heading_rad", "xy_m"):
        if len(getattr(al, name)) != n:
            raise ValueError(f"result.{name} has {len(getattr(al, name))} entries for {n} frames")
    if not (np.all(np.isfinite(al.s_m)) and np.all(np.isfinite(al.xy_m)) and np.all(np.isfinite(al.heading_rad))):
        raise ValueError("result contains NaN or infinite values")
    return al, int(d["revision"]), int(d.get("previous", 0))


def _read(path: Path) -> tuple[Alignment, int, int]:
    try:
        return _from_dict(json.loads(path.read_bytes()))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise SessionError(path, f"corrupt alignment file, not valid JSON ({exc}); it was left as it is") from None
    except (KeyError, ValueError, TypeError, AttributeError, NavvizError) as exc:
        raise SessionError(path, f"corrupt alignment file ({exc!r}); it was left as it is") from None


def _history_path(folder: Path, revision: int) -> Path:
    return folder / HISTORY_DIR / f"rev_{revision:06d}.json"


def alignment_history(folder: Path | str) -> list[int]:
    """Revisions kept in the history folder, oldest first."""
    h = Path(folder) / HISTORY_DIR
    return sorted(int(p.stem[4:]) for p in h.glob("rev_*.json") if p.stem[4:].isdigit()) if h.is_dir() else []


def _fsync_dir(folder: Path) -> None:
    fd = os.open(folder, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def _locked(folder: Path) -> Iterator[None]:
    """An exclusive lock on the session's alignment (other processes wait)."""
    with open(folder / LOCK_FILE, "a+b") as f:
        fcntl.flock(f.fileno(), fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)


def current_revision(folder: Path | str) -> int:
    """Revision of the file on disk (0 if none); a corrupt file counts as the newest history entry."""
    folder = Path(folder)
    path = folder / L.ALIGNMENT
    if not path.exists():
        return 0
    try:
        return _read(path)[1]
    except SessionError:
        hist = alignment_history(folder)
        return hist[-1] if hist else 0


def _write(folder: Path, al: Alignment, expected_revision: int, previous: int) -> int:
    with _locked(folder):
        found = current_revision(folder)
        if found != expected_revision:
            raise AlignmentConflict(folder / L.ALIGNMENT, expected_revision, found)
        revision = max([found, *alignment_history(folder)]) + 1
        data = json.dumps(_to_dict(al, revision, previous)).encode()
        path = folder / L.ALIGNMENT
        if path.exists():
            try:
                _read(path)
            except SessionError:  # keep the corrupt file for inspection rather than losing it
                os.replace(path, path.with_name(f"{path.name}.corrupt-{int(time.time())}"))
        atomic_write_bytes(_history_path(folder, revision), data)
        atomic_write_bytes(path, data)
        clear_alignment_stale(folder)  # solved against the current route and map
        _fsync_dir(folder)
        return revision


def save_alignment(folder: Path | str, alignment: Alignment, expected_revision: int) -> int:
    """Save ``alignment`` as the next revision; returns it.

    ``expected_revision``: the revision the caller loaded (0 when there was no file).
    Raises AlignmentConflict when the file's revision differs.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise SessionError(folder, "not a session folder")
    return _write(folder, alignment, expected_revision, previous=expected_revision)


def read_alignment(folder: Path | str) -> tuple[Alignment, int] | None:
    """The saved alignment and its revision, or None when the session has none."""
    path = Path(folder) / L.ALIGNMENT
    if not path.exists():
        return None
    al, rev, _ = _read(path)
    return al, rev


def load_alignment(folder: Path | str) -> tuple[Alignment, int]:
    """The session's alignment and revision; computes and saves one (revision 1) if missing."""
    folder = Path(folder)
    got = read_alignment(folder)
    session = Session.open(folder)
    if got is None:
        from navviz.route.align import align_session

        al = align_session(session)
        return al, save_alignment(folder, al, expected_revision=0)
    al, rev = got
    if stale_reasons(folder):
        return resolve_stale(session, al), rev
    if al.num_frames != session.num_frames:
        raise SessionError(folder / L.ALIGNMENT, f"alignment has {al.num_frames} frames, "
                           f"the session {session.num_frames}; re-run navviz align")
    return al, rev


def resolve_stale(session: Session, stale: Alignment) -> Alignment:
    """A fresh solve for a session whose route or map changed since ``stale`` was saved,
    keeping the pins that still fit (all of them if the aligner accepts them, else none)."""
    from navviz.route.align import align_session, session_route_points

    n_route = len(session_route_points(session, stale.settings))
    pins = tuple(p for p in stale.pins if p.frame < session.num_frames and p.route_index < n_route)
    try:
        return align_session(session, pins, stale.settings)
    except NavvizError:
        return align_session(session, (), stale.settings)


def load_revision(folder: Path | str, revision: int) -> Alignment:
    """One revision from the history folder."""
    path = _history_path(Path(folder), revision)
    if not path.exists():
        raise SessionError(path, f"no revision {revision} in the history")
    return _read(path)[0]


def undo_alignment(folder: Path | str, expected_revision: int) -> int:
    """Undo the last edit: restore the revision the current one replaced, as a new revision."""
    folder = Path(folder)
    path = folder / L.ALIGNMENT
    _, rev, previous = _read(path)
    if rev != expected_revision:
        raise AlignmentConflict(path, expected_revision, rev)
    if previous <= 0:
        raise NavvizError(f"{path}: nothing to undo (revision {rev} is the first)")
    hist_path = _history_path(folder, previous)
    if not hist_path.exists():
        raise SessionError(hist_path, f"revision {previous} is not in the history")
    old, _, old_previous = _read(hist_path)
    return _write(folder, old, expected_revision, previous=old_previous)
