"""Timings of one page, kept apart from the page's working objects.

The refresher, the player and the page only *report* to a ``Meter`` (one call per redraw,
per computed result, per played frame); the bench (``bench/bench_ui.py``) and the tests
read it. Bounded: the last ``MAX_SAMPLES`` of each.
"""

from __future__ import annotations

import threading
from collections import deque
from dataclasses import dataclass, field

MAX_SAMPLES = 2000


def _samples() -> deque[float]:
    return deque(maxlen=MAX_SAMPLES)


def _splits() -> deque[dict[str, float]]:
    return deque(maxlen=MAX_SAMPLES)


@dataclass
class Meter:
    """What a page measured (milliseconds)."""

    redraw_ms: deque[float] = field(default_factory=_samples)  # each draw, wall time
    latency_ms: deque[float] = field(default_factory=_samples)  # from a state change to its views pushed
    redraw_cpu_ms: deque[float] = field(default_factory=_samples)  # CPU time of the refresher thread per draw
    push_ms: deque[float] = field(default_factory=_samples)  # drawing + sending the views, per draw
    push_cpu_ms: deque[dict[str, float]] = field(default_factory=_splits)  # its CPU time per part, per draw
    compute_cpu_ms: deque[dict[str, float]] = field(default_factory=_splits)  # stage CPU times per computed result
    prefetch_hits: int = 0  # results playback found computed ahead
    frames_played: int = 0  # frames the player stepped to and saw drawn
    frames_advanced: int = 0  # frames of drive playback moved through (skipped ones too)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def redraw(self, wall_ms: float, latency_ms: float, cpu_ms: float) -> None:
        with self._lock:
            self.redraw_ms.append(wall_ms)
            self.latency_ms.append(latency_ms)
            self.redraw_cpu_ms.append(cpu_ms)

    def push(self, wall_ms: float, cpu_ms: dict[str, float]) -> None:
        with self._lock:
            self.push_ms.append(wall_ms)
            self.push_cpu_ms.append(cpu_ms)

    def computed(self, cpu_ms: dict[str, float]) -> None:
        with self._lock:
            self.compute_cpu_ms.append(dict(cpu_ms))

    def prefetch_hit(self) -> None:
        with self._lock:
            self.prefetch_hits += 1

    def played(self, frames: int = 1) -> None:
        """Playback drew one frame, ``frames`` frames on from the last (more than 1 when fast
        playback skips frames)."""
        with self._lock:
            self.frames_played += 1
            self.frames_advanced += frames
