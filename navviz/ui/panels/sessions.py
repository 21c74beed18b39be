"""The sessions dropdown (frames / km / provenance) and the page's status line."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from navviz.ui.panels.common import from_user
from navviz.ui.sessions import SessionInfo, list_sessions
from navviz.ui.state import AppState

NONE = "(no sessions found)"


@dataclass
class Handles:
    dropdown: Any
    info: Any
    status: Any
    by_label: dict[str, str]


def build(client: Any, state: AppState, open_session: Callable[[AppState, str], None]) -> Handles:
    """Add the dropdown; choosing an entry calls ``open_session(state, name)``."""
    infos = list_sessions(state.sessions_root)
    by_label = {i.label: i.name for i in infos}
    labels = list(by_label) or [NONE]
    initial = next((lab for lab, n in by_label.items() if n == state.session_name), labels[0])
    gui = client.gui
    with gui.add_folder("Session", order=0):
        dd = gui.add_dropdown("Drive", labels, initial_value=initial, hint="sessions inside the sessions root")
        rescan = gui.add_button("↻ Rescan sessions", hint="list the drives added to the sessions root since")
        info = gui.add_markdown("")
        status = gui.add_markdown("")
    h = Handles(dd, info, status, by_label)
    rescan.on_click(lambda _: rescan_sessions(h, state))

    @dd.on_update
    @from_user
    def _(_: Any) -> None:
        name = h.by_label.get(dd.value)
        if name is not None:
            open_session(state, name)

    return h


def rescan_sessions(h: Handles, state: AppState) -> None:
    """Read the sessions root again: new drives appear in the list, the open one stays chosen."""
    infos = list_sessions(state.sessions_root)
    by_label = {i.label: i.name for i in infos}
    current = next((lab for lab, n in by_label.items() if n == state.session_name), None)
    h.by_label.clear()
    h.by_label.update(by_label)
    h.dropdown.options = list(by_label) or [NONE]
    if current is not None:
        h.dropdown.value = current


def update(h: Handles, state: AppState, infos: list[SessionInfo] | None = None) -> None:
    """Show the opened drive (frames, km, duration, provenance) or a broken session's error."""
    if state.error:
        h.info.content = f"**Cannot open this session:** `{state.error}`"
    elif state.ctx is not None:
        s = state.ctx.session
        p = s.manifest.provenance
        h.info.content = (f"{s.num_frames} frames, {s.distance_m() / 1000:.2f} km, {s.duration_s:.0f} s · "
                          f"{p.kind}: {p.generator}")
    else:
        h.info.content = "No session open."
