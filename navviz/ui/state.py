"""What one page (browser tab) chose, behind one lock, and the thread that redraws it.

Viser runs GUI callbacks on a thread pool, so callbacks never draw: they change the
``AppState`` through ``state.set(...)`` (which takes the lock and wakes the refresher),
and one ``Refresher`` thread recomputes through the pure core and pushes the views.
Widgets are never the source of truth.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Literal, TypedDict, Unpack

import numpy as np

from navviz.route import Alignment, Pin
from navviz.ui.meter import Meter
from navviz.ui.pipeline import DriveContext, Probe
from navviz.ui.render import Toggles

log = logging.getLogger(__name__)
ClickMode = Literal["select frame", "pin route point", "break at route point"]
CLICK_MODES: tuple[str, ...] = ("select frame", "pin route point", "break at route point")


@dataclass
class EditState:
    """The alignment being edited: pins, undo / redo stacks of (pins, alignment), the
    frames the last re-solve moved, and the revision the edit started from."""

    pins: tuple[Pin, ...] = ()
    undo: list[Alignment] = field(default_factory=list)
    redo: list[Alignment] = field(default_factory=list)
    moved_frames: np.ndarray | None = None  # (n,) int64 frames whose aligned route point changed
    moved_m: np.ndarray | None = None  # (n,) float64 how far each moved along the route, metres
    dirty: bool = False  # unsaved edits (pins other than the saved revision's)
    saved_pins: tuple[Pin, ...] = ()  # the pins of the revision on disk (undoing back to them is clean again)
    message: str = ""


class StateChanges(TypedDict, total=False):
    """The fields ``AppState.set`` may change, with their types (a type checker checks
    every call; ``set`` refuses any other name at run time)."""

    session_name: str | None
    ctx: DriveContext | None
    error: str | None
    frame: int
    playing: bool
    speed: float
    probe: Probe
    toggles: Toggles
    click_mode: str
    selected_route_index: int | None
    edit: EditState
    recording: bool


@dataclass
class AppState:
    """One page's choices. Read and write under ``lock``; ``set`` wakes the refresher."""

    sessions_root: Path
    session_name: str | None = None
    ctx: DriveContext | None = None  # the opened session (None while none or broken)
    error: str | None = None  # a broken session's message, shown in the page
    frame: int = 0
    playing: bool = False
    speed: float = 1.0  # playback speed, multiples of the camera rate
    probe: Probe = field(default_factory=Probe)
    toggles: Toggles = field(default_factory=Toggles)
    click_mode: str = "select frame"
    selected_route_index: int | None = None
    edit: EditState = field(default_factory=EditState)
    recording: bool = False
    revision: int = 0  # bumped by every change; the refresher draws the newest
    changed_at: float = 0.0  # perf_counter() of the first change not drawn yet (for latency)
    lock: threading.RLock = field(default_factory=threading.RLock, repr=False)
    wake: threading.Event = field(default_factory=threading.Event, repr=False)

    def set(self, **changes: Unpack[StateChanges]) -> None:
        """Change fields under the lock and ask for a redraw."""
        unknown = set(changes) - set(StateChanges.__annotations__)
        if unknown:
            raise AttributeError(f"AppState.set: no settable field {sorted(unknown)}")
        with self.lock:
            ctx = changes.get("ctx", self.ctx)
            if "frame" in changes:  # every frame, from wherever it came, is one of the session's
                last = ctx.session.num_frames - 1 if ctx is not None else 2**31 - 1
                changes["frame"] = clamp_int(changes["frame"], 0, last)
                if changes["frame"] != self.frame and "selected_route_index" not in changes:
                    changes["selected_route_index"] = None  # a typed route point belongs to its frame
            for k, v in changes.items():
                setattr(self, k, v)
            if not self.changed_at:
                self.changed_at = time.perf_counter()
            self.revision += 1
        self.wake.set()

    def set_probe(self, **changes: Any) -> None:
        """Change probe fields (validated by ``Probe``'s checks: a browser's values arrive as
        plain strings and numbers, so they are not typed finer here)."""
        with self.lock:
            self.set(probe=replace(self.probe, **changes))

    def set_toggles(self, **changes: Any) -> None:
        with self.lock:
            self.set(toggles=replace(self.toggles, **changes))

    def step(self, delta: int) -> None:
        """Move the frame by ``delta`` within the session."""
        with self.lock:
            if self.ctx is not None:
                self.set(frame=min(max(self.frame + delta, 0), self.ctx.session.num_frames - 1))


def clamp_int(value: Any, lo: int, hi: int) -> int:
    """``value`` as an int within [lo, hi] (a browser may send anything: -1, 999999, NaN -> lo)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        return lo
    if v != v:
        return lo
    return int(min(max(round(v) if abs(v) < 1e15 else v, lo), hi))


class Refresher:
    """One thread per page: waits for a change, then calls ``draw(state)`` once for the
    newest state (changes that arrive while drawing coalesce into one more draw); each
    draw's time goes to ``meter``."""

    def __init__(self, state: AppState, draw: Callable[[AppState], None], meter: Meter | None = None) -> None:
        self.state, self.draw = state, draw
        self.meter = meter or Meter()
        self.drawn_revision = -1
        self.failures = 0  # draws that raised past the page's own handling (logged, the thread goes on)
        self.done = threading.Condition()
        self._stop = False
        self.thread = threading.Thread(target=self._run, name="navviz-refresh", daemon=True)
        self.thread.start()

    def _run(self) -> None:
        while not self._stop:
            self.state.wake.wait(timeout=0.5)
            if self._stop:
                return
            self.state.wake.clear()
            with self.state.lock:
                rev, changed_at = self.state.revision, self.state.changed_at
                self.state.changed_at = 0.0
            if rev == self.drawn_revision:
                continue
            t0, c0 = time.perf_counter(), time.thread_time()
            try:
                self.draw(self.state)
            except Exception:  # noqa: BLE001 - the last guard: this thread must outlive any redraw
                self.failures += 1  # (the page shows its own errors; this only keeps the tab alive)
                log.exception("navviz: a redraw failed")
            finally:
                t1 = time.perf_counter()
                self.meter.redraw(1000.0 * (t1 - t0), 1000.0 * (t1 - (changed_at or t0)),
                                  1000.0 * (time.thread_time() - c0))
                with self.done:
                    self.drawn_revision = rev
                    self.done.notify_all()

    def wait_drawn(self, revision: int, timeout_s: float = 30.0) -> bool:
        """Block until a draw of ``revision`` (or newer) finished; False on timeout."""
        with self.done:
            return self.done.wait_for(lambda: self.drawn_revision >= revision, timeout=timeout_s)

    def stop(self) -> None:
        self._stop = True
        self.state.wake.set()


# Playback pushes at most this many frames a second. Faster playback (4x, 8x of a 10 Hz camera)
# skips frames instead: the browser cannot paint 40 camera images a second (headless Chromium on
# 2 cores painted 0.8 a second while the server pushed 37.5, and queued the rest), and the time
# shown still runs at the chosen speed. A recording never skips (it carries every frame).
# 15 since the page paints its 2D views without waiting for the 3D scene (docs/web-tool.md):
# at 4x it then paints 12.0 of the 13.3 frames a second pushed (9.9 at 10; at 20 it paints
# 12.7 of 20, dropping a third).
MAX_PUSH_HZ = 15.0


def play_step(rate_hz: float, speed: float, recording: bool = False, max_push_hz: float = MAX_PUSH_HZ) -> int:
    """Frames playback advances per push: 1 up to ``max_push_hz`` frames a second, more above."""
    if recording or not np.isfinite(max_push_hz):
        return 1
    return max(1, math.ceil(rate_hz * speed / max_push_hz - 1e-9))


class Player:
    """Playback: while ``state.playing``, advances ``play_step`` frames per push and pushes
    every ``step / (rate * speed)`` seconds, never faster than the page can draw (it waits
    for each pushed frame to be drawn)."""

    def __init__(self, state: AppState, refresher: Refresher, rate_hz: Callable[[], float]) -> None:
        self.state, self.refresher, self.rate_hz = state, refresher, rate_hz
        self.max_push_hz = MAX_PUSH_HZ  # (inf: push every frame; bench_ui.py measures drawing so)
        self._stop = False
        self.thread = threading.Thread(target=self._run, name="navviz-player", daemon=True)
        self.thread.start()

    def step(self, speed: float | None = None, recording: bool | None = None) -> int:
        """The frames a push advances at ``speed`` (default: the state's; the page prefetches
        the frame that far on)."""
        speed = self.state.speed if speed is None else speed
        recording = self.state.recording if recording is None else recording
        return play_step(self.rate_hz(), speed, recording, self.max_push_hz)

    def _run(self) -> None:
        deadline: float | None = None  # when the next push is due: pushes keep to the drive's clock
        while not self._stop:
            if not self.state.playing or self.state.ctx is None:
                deadline = None
                time.sleep(0.05)
                continue
            t0 = time.perf_counter()
            with self.state.lock:
                last = self.state.ctx.session.num_frames - 1
                if self.state.frame >= last:
                    self.state.set(playing=False)
                    continue
                speed = self.state.speed  # one reading: the step and its period agree
                step = min(self.step(speed), last - self.state.frame)
                self.state.set(frame=self.state.frame + step)
                rev = self.state.revision
            self.refresher.wait_drawn(rev, timeout_s=5.0)
            self.refresher.meter.played(step)
            period = step / max(self.rate_hz() * speed, 1e-3)
            # due one period after the last push was due (no drift from the loop's own time);
            # when the page fell behind by more than a period, one period from now
            now = time.perf_counter()
            deadline = (t0 if deadline is None or now - deadline > period else deadline) + period
            time.sleep(max(0.0, deadline - now))

    def stop(self) -> None:
        self._stop = True
