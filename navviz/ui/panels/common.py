"""Small helpers shared by the panels."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def from_user(fn: Callable[[Any], None]) -> Callable[[Any], None]:
    """Wrap a GUI callback so it runs only for changes a browser made (viser also calls
    callbacks synchronously when the server assigns ``.value``; those are redraws)."""

    def cb(event: Any) -> None:
        if event.client is None:
            return
        fn(event)

    return cb


def fmt(v: float, unit: str = "", digits: int = 3) -> str:
    """A metric for the page: '-' for NaN."""
    if v is None or v != v:
        return "–"
    return f"{v:.{digits}f}{unit}"
