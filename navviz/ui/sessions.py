"""The sessions root: which drives the page may open, and a one-line summary of each.

Only direct sub-folders of the root are offered, and a name is resolved strictly inside
the root (no ``..``, no absolute paths, no symlinks that lead out), so the page can never
open an arbitrary folder of the machine.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from navviz.errors import NavvizError, SessionError
from navviz.session import files
from navviz.session import layout as L


class SessionPathError(NavvizError):
    """A session name that does not name a folder inside the sessions root."""


@dataclass(frozen=True)
class SessionInfo:
    """What the sessions dropdown shows: ``name``, ``frames``, ``km`` driven (None when
    unknown) and ``provenance`` (e.g. "simulator" or "import: kitti"), or ``problem``."""

    name: str
    frames: int
    km: float | None
    provenance: str
    problem: str | None = None

    @property
    def label(self) -> str:
        """One line for the dropdown."""
        if self.problem:
            return f"{self.name} (broken)"
        km = "?" if self.km is None else f"{self.km:.2f} km"
        return f"{self.name} ({self.frames} frames, {km}, {self.provenance})"


def resolve_session(root: Path, name: str) -> Path:
    """The folder of session ``name`` inside ``root``; raises ``SessionPathError`` for a
    name with path separators or ``..``, or one that resolves outside the root."""
    if not name or name in (".", "..") or "/" in name or "\\" in name or "\x00" in name:
        raise SessionPathError(f"{root}: {name!r} is not a session name inside the sessions root")
    root_r = Path(root).resolve()
    folder = (root_r / name).resolve()
    if folder.parent != root_r:
        raise SessionPathError(f"{root / name}: resolves outside the sessions root {root_r}")
    return folder


def _km_driven(folder: Path) -> float | None:
    """Kilometres along the precise poses (memory-mapped; None if unreadable)."""
    try:
        files.check_regular(folder / L.POSES)  # a FIFO would block np.load
        xy = np.load(folder / L.POSES, mmap_mode="r", allow_pickle=False)[:, :2]
        return float(np.sum(np.linalg.norm(np.diff(np.asarray(xy), axis=0), axis=1))) / 1000.0
    except (OSError, ValueError, IndexError, TypeError, SessionError):
        return None


def _summary(folder: Path) -> SessionInfo:
    """Read only the manifest (cheap for any drive length)."""
    try:
        raw = json.loads(files.read_text(folder / L.MANIFEST, files.MiB))  # never blocks on a FIFO
        frames = int(raw["counts"]["frames"])
        prov = raw.get("provenance", {})
        kind, source = str(prov.get("kind", "?")), str(prov.get("generator", ""))
        return SessionInfo(folder.name, frames, _km_driven(folder), f"{kind}: {source}" if source else kind)
    except SessionError as exc:
        return SessionInfo(folder.name, 0, None, "?", problem=str(exc))
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError) as exc:
        return SessionInfo(folder.name, 0, None, "?", problem=f"{folder / L.MANIFEST}: {exc}")


def list_sessions(root: Path) -> list[SessionInfo]:
    """Sessions directly inside ``root`` (folders with a manifest), sorted by name."""
    root = Path(root)
    if not root.is_dir():
        return []
    out = []
    for child in sorted(root.iterdir()):
        try:
            folder = resolve_session(root, child.name)
        except SessionPathError:
            continue
        if folder.is_dir() and (folder / L.MANIFEST).is_file():
            out.append(_summary(folder))
    return out
