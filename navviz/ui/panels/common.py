"""Small helpers shared by the panels."""

from __future__ import annotations

import time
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


def echo(handle: Any) -> None:
    """Send ``handle``'s value to the browser again, though the server already holds it.

    A redraw can push a value (the route point of a new frame, playback's next frame) while
    the user's own edit is on its way to the server; the browser then shows the pushed
    value, and when the user's edit lands, viser skips the redraw that sets it back (it sends
    a value only when it differs from the one the server holds), so the box would show a
    number other than the one the server uses. Echoing the user's value after it lands puts
    it back. ``_queue_update`` is viser's own send of one property (pinned viser 1.1.1; the
    browser tests of the crossing, for the route point and the frame box, cover it)."""
    handle._queue_update("value", handle.value)


def send_now(client: Any, timeout_s: float = 0.1) -> bool:
    """Flush what was queued for ``client`` and wait (at most ``timeout_s``) until viser's
    sender has taken it as a window of its own, so what is queued next goes in a later one.
    Reads viser's message buffer (pinned viser 1.1.1); where that is not there, only flushes.
    True when the window was taken."""
    client.flush()
    try:
        server = client._viser_server._websock_server
        buf = server._client_state_from_id[client.client_id].message_buffer
        target = buf.message_counter - 1
        cursors = buf.generator_cursors
    except (AttributeError, KeyError):
        return False
    deadline = time.perf_counter() + timeout_s
    while cursors.get(client.client_id, target) < target:
        if time.perf_counter() > deadline:
            return False
        time.sleep(0.0005)
    return True


def fmt(v: float, unit: str = "", digits: int = 3) -> str:
    """A metric for the page: '-' for NaN."""
    if v is None or v != v:
        return "–"
    return f"{v:.{digits}f}{unit}"


class Shown:
    """What a page last pushed for each view, by a key of everything the view depends on,
    so a redraw re-encodes and resends only the views whose inputs changed (a probe change
    leaves the laser points and the ground map alone; a frame step leaves the map's pins)."""

    def __init__(self) -> None:
        self._keys: dict[str, object] = {}

    def changed(self, view: str, key: object) -> bool:
        """True (and ``key`` remembered) when ``view`` last showed something else."""
        if self._keys.get(view, _NONE) == key:
            return False
        self._keys[view] = key
        return True

    def forget(self, view: str | None = None) -> None:
        """Make ``view`` (every view if None) push again on the next redraw."""
        if view is None:
            self._keys.clear()
        else:
            self._keys.pop(view, None)


_NONE = object()
