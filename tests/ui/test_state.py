"""The page's state machinery: changes coalesce into redraws, playback steps frames."""

from __future__ import annotations

import threading
import time
from pathlib import Path

import pytest
from factories import write_tiny_session

from navviz.session import Session
from navviz.ui.meter import Meter
from navviz.ui.pipeline import DriveContext, Probe
from navviz.ui.state import AppState, Player, Refresher


def test_refresher_draws_the_newest_state_and_coalesces(tmp_path: Path) -> None:
    st = AppState(tmp_path)
    seen, gate = [], threading.Event()

    def draw(s: AppState) -> None:
        gate.wait(5)
        seen.append(s.frame)

    r = Refresher(st, draw)
    st.set(frame=1)
    time.sleep(0.1)  # the first draw is now blocked in `draw`
    for f in range(2, 30):
        st.set(frame=f)
    gate.set()
    assert r.wait_drawn(st.revision, 10)
    r.stop()
    assert seen[-1] == 29 and len(seen) <= 3  # 29 changes, at most a few draws


def test_probe_is_validated() -> None:
    with pytest.raises(ValueError):
        Probe(source="backwards")
    with pytest.raises(ValueError):
        Probe(lateral_m=float("nan"))


def test_player_steps_until_the_end(tmp_path: Path) -> None:
    ctx = DriveContext.open(Session.open(write_tiny_session(tmp_path / "d", frames=12)))
    st = AppState(tmp_path, ctx=ctx)
    meter = Meter()
    r = Refresher(st, lambda s: None, meter)
    p = Player(st, r, lambda: 100.0)
    st.set(playing=True)
    t0 = time.time()
    while st.playing and time.time() - t0 < 10:
        time.sleep(0.02)
    p.stop()
    r.stop()
    assert not st.playing and st.frame == 11 and meter.frames_played == 11
    assert len(meter.redraw_ms) >= 11  # the refresher reported each draw
