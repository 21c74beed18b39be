"""The alignment file of a session: atomic saves, a revision number, history and undo.

``alignment.json`` holds the result, the pins, the solver settings and a revision number.
Every save is written to a temporary file, fsynced and renamed over the old one (all or
nothing), and a copy goes to ``alignment.history/rev_NNNNNN.json`` so an edit can be
undone. Saves are optimistic: ``save_alignment(folder, alignment, expected_revision)``
raises ``AlignmentConflict`` when someone else saved since that revision was read (two
browser tabs). A corrupt file raises ``SessionError`` naming it and is never overwritten
by a read.

History policy: ``alignment.history/`` keeps the newest ``HISTORY_KEEP`` (100) revisions,
revision 1 (the first, usually the plain DTW) and every revision saved with ``keep=True``
(``navviz align --keep-revision``; listed in ``alignment.history/KEEP``); older ones are
deleted at the next save. Temporary files of a save that was killed (``*.tmp<pid>`` of a
process that is gone) are deleted at the next save too.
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
from navviz.session import files as F
from navviz.session import layout as L
from navviz.session.stale import clear_alignment_stale, stale_reasons

SCHEMA = "navviz.alignment"
SCHEMA_VERSION = 1
HISTORY_DIR = "alignment.history"
LOCK_FILE = ".alignment.lock"
HISTORY_KEEP = 100  # newest revisions kept in the history (besides revision 1 and kept ones)
KEEP_FILE = "KEEP"  # revisions saved with keep=True, one number a line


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
    if (al.route_index < 0).any():
        raise ValueError("result.route_index has negative entries")
    for name in ("route_index", "s_m", "heading_rad", "xy_m"):
        if len(getattr(al, name)) != n:
            raise ValueError(f"result.{name} has {len(getattr(al, name))} entries for {n} frames")
    if not (np.all(np.isfinite(al.s_m)) and np.all(np.isfinite(al.xy_m)) and np.all(np.isfinite(al.heading_rad))):
        raise ValueError("result contains NaN or infinite values")
    return al, int(d["revision"]), int(d.get("previous", 0))


def _read(path: Path) -> tuple[Alignment, int, int]:
    try:
        d = json.loads(F.read_bytes(path))
        if not isinstance(d, dict):
            raise TypeError("expected a JSON object")
        return _from_dict(d)
    except (json.JSONDecodeError, UnicodeDecodeError, RecursionError) as exc:
        raise SessionError(path, f"corrupt alignment file, not valid JSON ({exc}); it was left as it is") from None
    except SessionError:
        raise
    except (KeyError, ValueError, TypeError, AttributeError, OverflowError, NavvizError) as exc:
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


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def clean_stale_temps(folder: Path) -> list[Path]:
    """Delete ``*.tmp<pid>`` files of killed saves (their process is gone); returns them."""
    removed = []
    for d in (folder, folder / HISTORY_DIR):
        for p in d.glob("*.tmp*") if d.is_dir() else ():
            pid = p.name.rsplit(".tmp", 1)[1]
            if pid.isdigit() and int(pid) != os.getpid() and not _pid_alive(int(pid)):
                p.unlink(missing_ok=True)
                removed.append(p)
    return removed


def kept_revisions(folder: Path | str) -> set[int]:
    """Revisions saved with ``keep=True`` (never pruned)."""
    p = Path(folder) / HISTORY_DIR / KEEP_FILE
    try:
        return {int(v) for v in F.read_text(p, F.MiB).split() if v.isdigit()}
    except SessionError:
        return set()


def prune_history(folder: Path, keep_last: int = HISTORY_KEEP) -> list[int]:
    """Apply the history policy (module docstring); returns the revisions deleted."""
    revs = alignment_history(folder)
    keep = set(revs[-keep_last:]) | {1} | kept_revisions(folder)
    gone = [r for r in revs if r not in keep]
    for r in gone:
        _history_path(folder, r).unlink(missing_ok=True)
    return gone


def _write(folder: Path, al: Alignment, expected_revision: int, previous: int, keep: bool = False) -> int:
    try:
        return _write_locked(folder, al, expected_revision, previous, keep)
    except OSError as exc:
        raise SessionError(folder / L.ALIGNMENT, f"cannot save the alignment ({exc.strerror or exc})") from None


def _write_locked(folder: Path, al: Alignment, expected_revision: int, previous: int, keep: bool) -> int:
    with _locked(folder):
        clean_stale_temps(folder)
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
        if keep:
            kept = sorted(kept_revisions(folder) | {revision})
            atomic_write_bytes(folder / HISTORY_DIR / KEEP_FILE, "".join(f"{r}\n" for r in kept).encode())
        atomic_write_bytes(path, data)
        clear_alignment_stale(folder)  # solved against the current route and map
        _fsync_dir(folder)
        prune_history(folder)
        return revision


def save_alignment(folder: Path | str, alignment: Alignment, expected_revision: int, keep: bool = False) -> int:
    """Save ``alignment`` as the next revision; returns it.

    ``expected_revision``: the revision the caller loaded (0 when there was no file).
    ``keep``: never prune this revision from the history. Raises AlignmentConflict when the
    file's revision differs, SessionError when it cannot be written.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise SessionError(folder, "not a session folder")
    return _write(folder, alignment, expected_revision, previous=expected_revision, keep=keep)


def read_alignment(folder: Path | str) -> tuple[Alignment, int] | None:
    """The saved alignment and its revision, or None when the session has none."""
    path = Path(folder) / L.ALIGNMENT
    if not path.exists() and not path.is_symlink():
        return None
    al, rev, _ = _read(path)
    return al, rev


def load_alignment(folder: Path | str, save: bool = False) -> tuple[Alignment, int]:
    """The session's alignment and revision. When it has none, one is computed: ``save``
    (the web tool, the training cache) stores it as revision 1 where the folder is writable;
    otherwise (read commands never write into a session) it is returned as revision 0."""
    folder = Path(folder)
    got = read_alignment(folder)
    session = Session.open(folder)
    if got is None:
        from navviz.route.align import align_session

        al = align_session(session)
        if not save or not os.access(folder, os.W_OK):
            return al, 0
        return al, save_alignment(folder, al, expected_revision=0)
    al, rev = got
    if stale_reasons(folder):
        return resolve_stale(session, al), rev
    problem = _mismatch(session, al)
    if problem:
        raise SessionError(folder / L.ALIGNMENT, f"{problem}; re-run navviz align")
    return al, rev


def _mismatch(session: Session, al: Alignment) -> str | None:
    """What makes ``al`` unusable with ``session`` (frame count, route indices, pins), or None."""
    if al.num_frames != session.num_frames:
        return f"alignment has {al.num_frames} frames, the session {session.num_frames}"
    from navviz.route.align import session_route_points

    try:
        m = len(session_route_points(session, al.settings))
    except NavvizError:
        return None  # the route itself is broken: that error is the session's, reported when it is used
    if al.num_frames and int(al.route_index.max()) >= m:
        return f"route_index up to {int(al.route_index.max())}, the route has {m} points"
    bad = [p for p in al.pins if p.frame >= session.num_frames or p.route_index >= m]
    if bad:
        return f"pin {bad[0].frame}:{bad[0].route_index} outside {session.num_frames} frames x {m} route points"
    return None


def validate_alignment(folder: Path | str) -> list[SessionError]:
    """The problems of a session's ``alignment.json`` (none when it has no file)."""
    folder = Path(folder)
    try:
        got = read_alignment(folder)
        if got is None:
            return []
        if stale_reasons(folder):
            return []  # the route or map changed since: it is re-solved when loaded
        problem = _mismatch(Session.open(folder), got[0])
    except SessionError as exc:
        return [exc]
    return [SessionError(folder / L.ALIGNMENT, problem)] if problem else []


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
