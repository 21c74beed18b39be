"""Weak path labels computed off the redraw path, so slow labels never block the page.

The weak label of a frame does not depend on anything the user probes, so it is computed
once per frame on a worker thread and kept in a small LRU cache. A redraw that finds no
label yet shows the prediction at once (metrics that need the label read "–") and the
worker asks for one more redraw when the label is ready. A label that fails is kept as
its error message (``error(frame)``), which the page shows instead of the metrics.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable

from navviz.labels import PathLabel
from navviz.labels import weak_label as _weak_label
from navviz.session import Session


class LabelFailed:
    """A frame whose label could not be computed, and why (one line)."""

    def __init__(self, message: str) -> None:
        self.message = message


class LabelCache:
    """``get(frame)``: the label if computed, else None (and the frame is queued)."""

    def __init__(self, session: Session, on_ready: Callable[[int], None], capacity: int = 256) -> None:
        self.session, self.on_ready, self.capacity = session, on_ready, capacity
        self._labels: OrderedDict[int, PathLabel | LabelFailed] = OrderedDict()
        self._wanted: int | None = None
        self._cond = threading.Condition()
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="navviz-labels", daemon=True)
        self._thread.start()

    def get(self, frame: int) -> PathLabel | None:
        with self._cond:
            if frame in self._labels:
                self._labels.move_to_end(frame)
                return _label(self._labels[frame])
            self._wanted = frame  # only the newest request matters (playback skips ahead)
            self._cond.notify()
            return None

    def want(self, frame: int) -> None:
        """Queue ``frame`` for the worker unless it is known (playback asks a few frames
        ahead, so the label is there when the frame is shown)."""
        with self._cond:
            if frame not in self._labels:
                self._wanted = frame
                self._cond.notify()

    def peek(self, frame: int) -> PathLabel | None:
        """The label if computed, without queueing this frame."""
        with self._cond:
            return _label(self._labels.get(frame))

    def error(self, frame: int) -> str | None:
        """Why the label of ``frame`` failed, if it did."""
        with self._cond:
            got = self._labels.get(frame)
            return got.message if isinstance(got, LabelFailed) else None

    def has(self, frame: int) -> bool:
        with self._cond:
            return frame in self._labels

    def compute_now(self, frame: int) -> PathLabel | None:
        """Compute (or fetch) synchronously: for scripts and tests that need the metrics."""
        with self._cond:
            if frame in self._labels:
                return _label(self._labels[frame])
        got = self._compute(frame)
        self._store(frame, got)
        return _label(got)

    def _compute(self, frame: int) -> PathLabel | LabelFailed:
        try:
            return _weak_label(self.session, frame)
        except Exception as exc:  # noqa: BLE001 - any failure is shown in the page, the worker carries on
            return LabelFailed(f"weak label of frame {frame} failed: {type(exc).__name__}: {exc}")

    def _store(self, frame: int, got: PathLabel | LabelFailed) -> None:
        with self._cond:
            self._labels[frame] = got
            while len(self._labels) > self.capacity:
                self._labels.popitem(last=False)

    def _run(self) -> None:
        try:  # lowest CPU priority: the labels must never slow the redraws down (Linux: per thread)
            os.setpriority(os.PRIO_PROCESS, threading.get_native_id(), 19)
        except (AttributeError, OSError):
            pass
        while True:
            with self._cond:
                while self._wanted is None and not self._stop:
                    self._cond.wait()
                if self._stop:
                    return
                frame, self._wanted = self._wanted, None
                assert frame is not None  # the wait above ends only with a frame wanted (or stop)
                if frame in self._labels:
                    continue
            self._store(frame, self._compute(frame))
            self.on_ready(frame)

    def stop(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify()


def _label(got: PathLabel | LabelFailed | None) -> PathLabel | None:
    return got if isinstance(got, PathLabel) else None
