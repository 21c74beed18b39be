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
from navviz.ui.state import MAX_PUSH_HZ, AppState, Player, Refresher, play_step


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


def _play(tmp_path: Path, frames: int, rate_hz: float, recording: bool = False) -> tuple[AppState, Meter, list[int]]:
    """Play a tiny drive to its end at ``rate_hz`` (speed 1); (state, meter, frames drawn while playing)."""
    ctx = DriveContext.open(Session.open(write_tiny_session(tmp_path / "d", frames=frames)))
    st = AppState(tmp_path, ctx=ctx, recording=recording)
    meter, drawn = Meter(), []
    r = Refresher(st, lambda s: drawn.append(s.frame) if s.playing and s.frame else None, meter)  # (frame 0:
    # the draw of the press on Play itself, which a step may coalesce)
    p = Player(st, r, lambda: rate_hz)
    st.set(playing=True)
    t0 = time.time()
    while st.playing and time.time() - t0 < 20:
        time.sleep(0.02)
    p.stop()
    r.stop()
    return st, meter, drawn


def test_player_steps_until_the_end(tmp_path: Path) -> None:
    st, meter, drawn = _play(tmp_path, 12, MAX_PUSH_HZ)  # up to MAX_PUSH_HZ frames/s: every frame is pushed
    assert not st.playing and st.frame == 11 and meter.frames_played == 11
    assert drawn == list(range(1, 12))  # the refresher drew each frame
    assert len(meter.redraw_ms) >= 11  # and reported each draw


def test_fast_playback_skips_frames_but_a_recording_does_not(tmp_path: Path) -> None:
    """At 100 frames/s the player pushes every 10th frame (the browser could not paint them
    all) and still advances 100 frames a second of drive; a recording draws every frame."""
    st, meter, drawn = _play(tmp_path / "fast", 60, 10 * MAX_PUSH_HZ)
    assert play_step(10 * MAX_PUSH_HZ, 1.0) == 10 and play_step(10.0, 0.5) == 1
    assert play_step(10.0, 4.0, max_push_hz=10.0) == 4 and play_step(10.0, 4.0, max_push_hz=15.0) == 3
    assert not st.playing and st.frame == 59 and meter.frames_advanced == 59 and meter.frames_played == 6
    assert drawn == [10, 20, 30, 40, 50, 59], drawn
    st, meter, drawn = _play(tmp_path / "rec", 30, 10 * MAX_PUSH_HZ, recording=True)
    assert st.frame == 29 and drawn == list(range(1, 30)) and meter.frames_played == meter.frames_advanced == 29


