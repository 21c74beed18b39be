"""The timeline: frame slider, play / pause, speed, step; hotkeys space (play / pause),
← / → and J / L (step back / forward; ``keys`` keeps the arrows from viser's 3D camera)."""

from __future__ import annotations

import threading
from dataclasses import dataclass
from typing import Any

from navviz.ui.panels import keys
from navviz.ui.panels.common import echo, from_user
from navviz.ui.state import AppState, clamp_int

SPEEDS = ("0.25x", "0.5x", "1x", "2x", "4x", "8x")
FINE_FRAMES = 30  # the fine scrubber's reach either side
TYPING_S = 0.6  # a frame number that could be the start of a longer one waits this long for its next digit


class TypedFrame:
    """The frame box sends every keystroke: typing 300 sends 3, 30, 300, and the page used
    to jump to each. A value that could still grow by a digit (``3`` of 549 frames) waits
    ``TYPING_S`` for the next keystroke; a value that extends it (``30``) replaces it; a
    value that cannot grow (``300``), or one that does not extend the waiting one (a
    slider drag: 3 then 4), applies at once. ``apply(frame)`` is called at most once per
    value, from the caller's thread or a timer's."""

    def __init__(self, apply: Any, wait_s: float = TYPING_S) -> None:
        self.apply, self.wait_s = apply, wait_s
        self._lock = threading.Lock()
        self._waiting: tuple[int, threading.Timer] | None = None

    def waiting(self) -> int | None:
        with self._lock:
            return self._waiting[0] if self._waiting else None

    def sent(self, value: int, last_frame: int) -> None:
        """The browser sent ``value`` (already clamped to [0, last_frame])."""
        with self._lock:
            waiting = self._waiting
            if waiting is not None:
                waiting[1].cancel()
                self._waiting = None
            extends = waiting is not None and value > waiting[0] and str(value).startswith(str(waiting[0]))
            can_grow = 0 < value and value * 10 <= last_frame
            if can_grow and (waiting is None or extends):
                timer = threading.Timer(self.wait_s, self._fire, args=(value,))
                timer.daemon = True
                self._waiting = (value, timer)
                timer.start()
                return
        self.apply(value)

    def cancel(self) -> None:
        with self._lock:
            if self._waiting is not None:
                self._waiting[1].cancel()
                self._waiting = None

    def _fire(self, value: int) -> None:
        with self._lock:
            if self._waiting is None or self._waiting[0] != value:
                return
            self._waiting = None
        self.apply(value)


@dataclass
class Handles:
    slider: Any
    play: Any
    speed: Any
    prev: Any
    next: Any
    readout: Any
    fine: Any = None
    fine_anchor: int = 0  # the frame the fine slider's 0 stands for
    fine_frame: int | None = None  # the frame it last set (moved elsewhere: it re-centres)
    typed: TypedFrame | None = None  # a frame number being typed in the frame box
    crossed: bool = False  # a frame was typed during playback: its pushes may have crossed it


def build(client: Any, state: AppState) -> Handles:
    gui = client.gui
    n = state.ctx.session.num_frames if state.ctx else 1
    with gui.add_folder("Timeline", order=1):
        slider = gui.add_slider("Frame", 0, max(n - 1, 1), 1, 0)
        fine = gui.add_slider("Fine (± frames)", -FINE_FRAMES, FINE_FRAMES, 1, 0,
                              hint=f"scrub frame by frame within {FINE_FRAMES} frames of where you started")
        play = gui.add_button("Play", hint="space")
        with gui.add_folder("Step and speed", expand_by_default=True):
            prev = gui.add_button("◀ step", hint="← or J")
            nxt = gui.add_button("step ▶", hint="→ or L")
            speed = gui.add_dropdown("Speed", SPEEDS, initial_value="1x")
        readout = gui.add_markdown("")
    h = Handles(slider, play, speed, prev, nxt, readout, fine)

    @fine.on_update
    @from_user
    def _(_: Any) -> None:
        with state.lock:
            h.fine_frame = clamp_int(h.fine_anchor + clamp_int(fine.value, -FINE_FRAMES, FINE_FRAMES), 0,
                                     state.ctx.session.num_frames - 1 if state.ctx else 0)
            state.set(frame=h.fine_frame, playing=False)

    def go(frame: int) -> None:
        with state.lock:
            crossed, h.crossed = h.crossed or state.playing, False
            moved = slider.value != frame  # a redraw pushed another frame while this one waited
            state.set(frame=frame, playing=False)
            if moved:
                slider.value = frame
        if crossed or moved:  # playback's pushes may have crossed this edit (a frame typed in the box)
            echo(slider)  # (not while paused: nothing else pushes, and echoes would tug at a drag)

    typed = h.typed = TypedFrame(go)

    @slider.on_update
    @from_user
    def _(_: Any) -> None:
        with state.lock:
            last = state.ctx.session.num_frames - 1 if state.ctx else 0
            value = clamp_int(slider.value, 0, last)  # (read first: the pause's redraw pushes the shown frame)
            if state.playing:  # a frame typed during playback pauses it at once (more digits may follow)
                h.crossed = True
                state.set(playing=False)
        typed.sent(value, last)

    play.on_click(lambda _: state.set(playing=not state.playing))
    prev.on_click(lambda _: state.step(-1))
    nxt.on_click(lambda _: state.step(+1))
    # a value outside the options (a hand-made websocket message) redraws the chosen one
    speed.on_update(from_user(lambda _: state.set(speed=float(speed.value.rstrip("x")))
                              if speed.value in SPEEDS else state.set()))
    for name, key, fn in (("play / pause", "space", lambda _: state.set(playing=not state.playing)),
                          ("step back", "J", lambda _: state.step(-1)), ("step forward", "L", lambda _: state.step(+1)),
                          ("step back (arrow)", "arrowleft", lambda _: state.step(-1)),
                          ("step forward (arrow)", "arrowright", lambda _: state.step(+1))):
        gui.add_command(f"timeline: {name}", hotkey=key).on_trigger(fn)
    keys.install(client)
    return h


def update(h: Handles, state: AppState) -> None:
    if state.ctx is None:  # nothing to step through: no range left from a previous drive
        h.readout.content = ""
        h.slider.value, h.slider.max, h.slider.disabled = 0, 1, True
        h.play.label = "Play"
        return
    h.slider.disabled = False
    s = state.ctx.session
    n = s.num_frames
    if h.slider.max != max(n - 1, 1):
        h.slider.max = max(n - 1, 1)
    if h.typed is None or h.typed.waiting() is None:  # (else: the box has more digits to come)
        h.slider.value = state.frame
    if state.frame != h.fine_frame:  # the frame moved by other means: the fine slider re-centres on it
        h.fine_anchor, h.fine_frame = state.frame, state.frame
        h.fine.value = 0
    h.play.label = "Pause" if state.playing else "Play"
    h.speed.value = f"{state.speed:g}x" if f"{state.speed:g}x" in SPEEDS else h.speed.value
    t = float(s.frame_stamp_s[state.frame] - s.frame_stamp_s[0])
    h.readout.content = f"frame **{state.frame}** / {n - 1} · t = **{t:.2f} s** (stamp {s.frame_stamp_s[state.frame]:.2f})"
