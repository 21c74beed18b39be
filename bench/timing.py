"""The one timing helper of the benches: warm up, then the median and best of ``repeats`` runs."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def timing_ms(fn: Callable[[], object], repeats: int, warmup: int = 3) -> tuple[float, float]:
    """(median, best) milliseconds of ``fn``; the best is what an unshared core gives."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times)), 1e3 * float(np.min(times))


def median_ms(fn: Callable[[], object], repeats: int) -> float:
    """Median milliseconds of ``fn`` after a warm-up."""
    return timing_ms(fn, repeats)[0]
