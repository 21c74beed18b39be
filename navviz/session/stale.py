"""The "saved alignment is stale" marker: written when the route or the map of a session changes.

The saved ``alignment.json`` was solved (and perhaps hand-pinned) against the route and map
of its time. When ``navviz route`` or ``navviz map`` replaces either, they write
``alignment.stale.json`` (what changed, when) instead of silently keeping the old solve:
``navviz info`` and the web tool say so, ``load_alignment`` re-solves (keeping the pins that
still fit) rather than using it, and the next save of an alignment removes the marker.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

from navviz.session import layout as L
from navviz.session.writer import atomic_write_bytes

ALIGNMENT_STALE = "alignment.stale.json"


def mark_alignment_stale(folder: Path | str, reason: str) -> bool:
    """Mark the saved alignment stale (reasons accumulate); False when there is none to mark."""
    folder = Path(folder)
    if not (folder / L.ALIGNMENT).is_file():
        return False
    reasons = [*stale_reasons(folder), {"reason": reason, "at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}]
    atomic_write_bytes(folder / ALIGNMENT_STALE, json.dumps({"reasons": reasons}, indent=1).encode())
    return True


def stale_reasons(folder: Path | str) -> list[dict[str, str]]:
    """The changes since the alignment was saved, oldest first (empty when it is current).

    An unreadable marker still counts as stale (its content is reported as unreadable)."""
    path = Path(folder) / ALIGNMENT_STALE
    if not path.is_file():
        return []
    try:
        reasons = json.loads(path.read_text())["reasons"]
        return [{"reason": str(r["reason"]), "at": str(r.get("at", ""))} for r in reasons]
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError):
        return [{"reason": f"{path.name} is unreadable", "at": ""}]


def stale_text(folder: Path | str) -> str | None:
    """One line for the user, or None when the alignment is current."""
    reasons = stale_reasons(folder)
    if not reasons:
        return None
    what = "; ".join(f"{r['reason']} ({r['at']})" if r["at"] else r["reason"] for r in reasons)
    return f"the saved alignment is stale: {what}; re-solve with navviz align (or save in the web tool)"


def clear_alignment_stale(folder: Path | str) -> None:
    """Remove the marker (called when an alignment is saved)."""
    (Path(folder) / ALIGNMENT_STALE).unlink(missing_ok=True)
