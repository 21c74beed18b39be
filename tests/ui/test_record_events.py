"""The page's recording carries what the user did, at the frame they did it (issue 21, 10)."""

from __future__ import annotations

from pathlib import Path

import pytest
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


@pytest.mark.filterwarnings("ignore::Warning")
def test_app_connect_url_streams_page_recordings_into_a_running_viewer(tmp_path: Path) -> None:
    """rerun's --connect / --url on the app: a page's recording goes to the user's viewer
    too (read back from it as a late client, as tests/log/test_live.py does)."""
    import sys

    from factories import require_tool

    from navviz.log.live import LiveViewer, rerun_binary
    from navviz.ui.app import live_of, parse_args

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "log"))
    from test_live import _late_client_rows

    require_tool(str(rerun_binary()))
    write_tiny_session(tmp_path / "drive", frames=10)
    ctx = DriveContext.open(Session.open(tmp_path / "drive"))
    st = AppState(tmp_path, session_name="drive", ctx=ctx, frame=3)
    st.edit = editor.fresh_edit(ctx)
    with LiveViewer.start() as viewer:
        live = live_of(parse_args(["--sessions", str(tmp_path), "--connect", "--url", viewer.grpc_url]))
        assert live.viewer.grpc_url == viewer.grpc_url
        server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
        try:
            h = record.build(server, st, live)
            st.set(recording=True)
            record.update(h, st, None, live)
            st.set(recording=False)
            record.update(h, st, None, live)
        finally:
            server.stop()
        rows = _late_client_rows(viewer, tmp_path, S.EVENTS)
    assert rows[S.EVENTS].get("frame", 0) >= 2, rows.get(S.EVENTS)
    assert h.last_path.is_file(), "the recording is saved in the session as well"
    with pytest.raises(Exception, match="--save"):
        live_of(parse_args(["--sessions", str(tmp_path), "--save", "x.rrd"]))


def test_compare_and_model_switches_land_in_one_recording_under_variants(tmp_path: Path) -> None:
    """Rerun cannot sync timelines across recordings: what the page showed for each model
    and instruction goes to ``variants/<model>/<instruction>/`` of the one recording."""
    from navviz.frame import Predictors
    from navviz.log.readback import read_rrd
    from navviz.ui.pipeline import Probe, compute_frame

    write_tiny_session(tmp_path / "drive", frames=10)
    predictors = Predictors()
    ctx = DriveContext.open(Session.open(tmp_path / "drive"), predictors)
    models = predictors.names()  # the shipped ones whose weights are here, and "geometric"
    st = AppState(tmp_path, session_name="drive", ctx=ctx, frame=2, probe=Probe(variant="geometric", compare=True))
    st.edit = editor.fresh_edit(ctx)
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        h = record.build(server, st, record.Live())
        st.set(recording=True)
        for frame, variant in ((2, "geometric"), (3, models[0])):
            st.set(frame=frame)
            st.set_probe(variant=variant, compare=variant == "geometric")
            res = compute_frame(ctx, frame, st.probe)
            record.update(h, st, res, record.Live())
        st.set(recording=False)
        record.update(h, st, None, record.Live())
    finally:
        server.stop()
    rows = read_rrd(h.last_path).rows
    for source in ("route", "straight", "left", "right"):
        assert rows[f"variants/geometric/{source}/path_prob"]["frame"] == 1
    assert rows[f"variants/{models[0]}/route/path_prob"]["frame"] >= 1
    assert f"variants/{models[0]}/left/path_prob" not in rows or models[0] == "geometric"
