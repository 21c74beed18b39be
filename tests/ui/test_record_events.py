"""The page's recording carries what the user did, at the frame they did it (issue 21, 10)."""

from __future__ import annotations

from pathlib import Path

import viser
from factories import write_tiny_session
from uihelpers import free_port

from navviz.log import streams as S
from navviz.log.readback import component_values
from navviz.route import Pin
from navviz.session import Session
from navviz.ui import editor
from navviz.ui.panels import record
from navviz.ui.pipeline import DriveContext
from navviz.ui.state import AppState


def test_recording_starts_at_the_shown_frame_and_logs_probe_and_pin_changes(tmp_path: Path) -> None:
    write_tiny_session(tmp_path / "drive", frames=30)
    ctx = DriveContext.open(Session.open(tmp_path / "drive"))
    st = AppState(tmp_path, session_name="drive", ctx=ctx, frame=18)
    st.edit = editor.fresh_edit(ctx)
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        h = record.build(server, st, record.Live())
        st.set(recording=True)
        record.update(h, st, None, record.Live())  # the draw that sees the toggle
        st.set(frame=20)
        st.set_probe(source="left", lateral_m=2.5)
        record.update(h, st, None, record.Live())
        st.set(frame=22)
        editor.pin(st, 22, int(ctx.alignment.route_index[22]) + 2)
        record.update(h, st, None, record.Live())
        record.update(h, st, None, record.Live())  # nothing changed: nothing logged
        st.set(recording=False)
        record.update(h, st, None, record.Live())
    finally:
        server.stop()
    events = [(f, v[0]) for f, v in component_values(h.last_path, S.EVENTS, "TextLog:text")]
    assert events[0] == (18, "recording_started session=drive"), events
    kinds = sorted((f, text.split()[0]) for f, text in events if not text.startswith("recording_stopped"))
    assert kinds == [(18, "probe"), (18, "recording_started"), (20, "probe_changed"), (22, "pins_changed")], events
    text = dict((t.split()[0], t) for _, t in events)
    assert "instruction=left" in text["probe_changed"] and "lateral_m=2.500" in text["probe_changed"]
    pin = next(p for p in st.edit.pins if p.frame == 22)
    assert isinstance(pin, Pin) and f"added=22:{pin.route_index}:pin" in text["pins_changed"]
