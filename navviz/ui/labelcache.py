"""Weak path labels computed off the redraw path, so slow labels never block the page.

The real path mask of a frame does not depend on anything the user probes, so it is
computed once per frame on a worker thread and kept in a small LRU cache. A redraw that
finds no mask yet shows the prediction at once (metrics that need the mask read "–") and
the worker asks for one more redraw when the mask is ready.
"""

from __future__ import annotations

import os
import threading
from collections import OrderedDict
from collections.abc import Callable

import numpy as np

from navviz.ui import seams


class LabelCache:
    """``get(frame)``: the mask if computed, else None (and the frame is queued)."""

    def __init__(self, session: object, on_ready: Callable[[int], None], capacity: int = 256) -> None:
        self.session, self.on_ready, self.capacity = session, on_ready, capacity
        self._masks: OrderedDict[int, np.ndarray | None] = OrderedDict()
        self._wanted: int | None = None
        self._cond = threading.Condition()
        self._stop = False
        self._thread = threading.Thread(target=self._run, name="navviz-labels", daemon=True)
        self._thread.start()

    def get(self, frame: int) -> np.ndarray | None:
        with self._cond:
            if frame in self._masks:
                self._masks.move_to_end(frame)
                return self._masks[frame]
            self._wanted = frame  # only the newest request matters (playback skips ahead)
            self._cond.notify()
            return None

    def peek(self, frame: int) -> np.ndarray | None:
        """The mask if computed, without queueing (during playback the worker would only
        compete with the redraws for the CPU)."""
        with self._cond:
            return self._masks.get(frame)

    def has(self, frame: int) -> bool:
        with self._cond:
            return frame in self._masks

    def compute_now(self, frame: int) -> np.ndarray | None:
        """Compute (or fetch) synchronously: for scripts and tests that need the metrics."""
        with self._cond:
            if frame in self._masks:
                return self._masks[frame]
        mask = seams.weak_path_mask(self.session, frame)
        self._store(frame, mask)
        return mask

    def _store(self, frame: int, mask: np.ndarray | None) -> None:
        with self._cond:
            self._masks[frame] = mask
            while len(self._masks) > self.capacity:
                self._masks.popitem(last=False)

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
                if frame in self._masks:
                    continue
            try:
                mask = seams.weak_path_mask(self.session, frame)
            except Exception:  # noqa: BLE001 - a frame without a label shows no real mask
                mask = None
            self._store(frame, mask)
            self.on_ready(frame)

    def stop(self) -> None:
        with self._cond:
            self._stop = True
            self._cond.notify()
