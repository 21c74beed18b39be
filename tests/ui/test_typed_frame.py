"""The frame box sends every keystroke; ``TypedFrame`` decides which values move the page
(issue 21, low: typing 300 jumped to 3, then 30, then 300)."""

from __future__ import annotations

import threading

from navviz.ui.panels.timeline import TypedFrame


class Applied:
    def __init__(self) -> None:
        self.frames: list[int] = []
        self.event = threading.Event()

    def __call__(self, frame: int) -> None:
        self.frames.append(frame)
        self.event.set()


def test_typing_a_number_applies_only_the_whole_number() -> None:
    got = Applied()
    typed = TypedFrame(got, wait_s=30.0)  # (a wait no test reaches: only the digits decide)
    for v in (3, 30, 300):
        typed.sent(v, 549)
    assert got.frames == [300]
    assert typed.waiting() is None


def test_a_number_that_could_grow_applies_when_no_digit_follows() -> None:
    got = Applied()
    typed = TypedFrame(got, wait_s=0.05)
    typed.sent(2, 549)
    typed.sent(25, 549)
    assert got.frames == [] and typed.waiting() == 25
    assert got.event.wait(10)
    assert got.frames == [25]


def test_values_that_cannot_grow_or_do_not_extend_apply_at_once() -> None:
    got = Applied()
    typed = TypedFrame(got, wait_s=30.0)
    typed.sent(60, 549)  # 600 > 549: no digit can follow
    typed.sent(0, 549)  # 0 does not grow
    typed.sent(3, 549)  # waits ...
    typed.sent(4, 549)  # ... and a value that does not extend it (a drag) goes at once
    assert got.frames == [60, 0, 4]
    typed.cancel()
    assert typed.waiting() is None
