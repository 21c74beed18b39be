"""Exact DTW: equals brute force on small random problems (free ends, windows, pins)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from navviz.route.align import AlignSettings, Pin, align
from navviz.route.dtw import dtw
from navviz.route.points import RoutePoints


def brute_force(a: np.ndarray, b: np.ndarray, start: tuple[int, int], end: tuple[int, int],
                masked: np.ndarray | None = None) -> float:
    """Plain O(n m) DTW over the full matrix; ``masked`` cells cost infinity."""
    n, m = len(a), len(b)
    d = np.linalg.norm(a[:, None] - b[None], axis=2)
    if masked is not None:
        d = np.where(masked, np.inf, d)
    g = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            best = 0.0 if (i == 0 and start[0] <= j <= start[1]) else np.inf
            if i > 0:
                best = min(best, g[i - 1, j], g[i - 1, j - 1] if j > 0 else np.inf)
            if j > 0:
                best = min(best, g[i, j - 1])
            g[i, j] = d[i, j] + best
    return float(g[n - 1, end[0]:end[1] + 1].min())


def path_cost(a: np.ndarray, b: np.ndarray, col_lo: np.ndarray, col_hi: np.ndarray) -> float:
    d = np.linalg.norm(a[:, None] - b[None], axis=2)
    return float(sum(d[i, col_lo[i]:col_hi[i] + 1].sum() for i in range(len(a))))


def check_path(col_lo: np.ndarray, col_hi: np.ndarray, start: tuple[int, int], end: tuple[int, int]) -> None:
    """A warping path: contiguous per row, monotone, steps of at most one column."""
    assert np.all(col_lo <= col_hi)
    assert start[0] <= col_lo[0] <= start[1]
    assert end[0] <= col_hi[-1] <= end[1]
    assert np.all(np.diff(col_lo) >= 0)
    assert np.all((col_lo[1:] - col_hi[:-1] >= 0) & (col_lo[1:] - col_hi[:-1] <= 1))


points = st.integers(1, 14)


@settings(max_examples=150, deadline=None)
@given(n=points, m=points, seed=st.integers(0, 10_000), data=st.data())
def test_dtw_equals_brute_force_with_windows(n: int, m: int, seed: int, data: st.DataObject) -> None:
    rng = np.random.default_rng(seed)
    a, b = rng.normal(0, 3, (n, 2)), rng.normal(0, 3, (m, 2))
    s0 = data.draw(st.integers(0, m - 1))
    s1 = data.draw(st.integers(s0, m - 1))
    e1 = data.draw(st.integers(s0, m - 1))
    e0 = data.draw(st.integers(0, e1))
    r = dtw(a, b, (s0, s1), (e0, e1))
    want = brute_force(a, b, (s0, s1), (e0, e1))
    assert abs(r.cost - want) < 1e-9 * max(1.0, want)
    check_path(r.col_lo, r.col_hi, (s0, s1), (e0, e1))
    assert abs(path_cost(a, b, r.col_lo, r.col_hi) - r.cost) < 1e-9 * max(1.0, want)


def test_dtw_fixed_ends_on_a_following_drive() -> None:
    """Longer case where pruning matters: a noisy drive along a curved route."""
    rng = np.random.default_rng(3)
    ang = np.cumsum(rng.normal(0, 0.1, 60))
    b = np.cumsum(np.stack([np.cos(ang), np.sin(ang)], 1) * 2.0, 0)
    t = np.sort(rng.uniform(0, 59, 200))
    a = np.stack([np.interp(t, np.arange(60), b[:, 0]), np.interp(t, np.arange(60), b[:, 1])], 1)
    a += rng.normal(0, 0.7, a.shape)
    for start, end in (((0, 0), (59, 59)), ((0, 59), (0, 59))):
        r = dtw(a, b, start, end)
        assert abs(r.cost - brute_force(a, b, start, end)) < 1e-7
        assert r.cells < 200 * 60  # pruning left cells out, and the answer is still exact


def _route(b: np.ndarray) -> RoutePoints:
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(b, axis=0), axis=1))])
    return RoutePoints(b, b.copy(), s, np.zeros(len(b)))


@settings(max_examples=120, deadline=None)
@given(n=st.integers(2, 14), m=st.integers(2, 12), seed=st.integers(0, 10_000),
       free_start=st.booleans(), free_end=st.booleans(), data=st.data())
def test_block_split_pins_equal_infinite_cost_mask(n: int, m: int, seed: int, free_start: bool,
                                                   free_end: bool, data: st.DataObject) -> None:
    """Pins solved as independent blocks == one DTW with row i masked except column j."""
    rng = np.random.default_rng(seed)
    a, b = rng.normal(0, 3, (n, 2)), rng.normal(0, 3, (m, 2))
    k = data.draw(st.integers(0, min(3, n)))
    frames = sorted(data.draw(st.lists(st.integers(0, n - 1), min_size=k, max_size=k, unique=True)))
    cols = sorted(data.draw(st.lists(st.integers(0, m - 1), min_size=k, max_size=k)))
    # adjacent pinned frames may advance at most one route point: keep only feasible sets
    for (f0, c0), (f1, c1) in zip(zip(frames, cols), zip(frames[1:], cols[1:])):
        if f1 == f0 + 1 and c1 - c0 > 1:
            return
    start = (0, m - 1) if free_start else (0, 0)
    end = (0, m - 1) if free_end else (m - 1, m - 1)
    if not free_start and frames and frames[0] == 0 and cols[0] != 0:
        start = (cols[0], cols[0])  # the pin itself fixes the start; mask says the same
    masked = np.zeros((n, m), bool)
    for f, c in zip(frames, cols):
        masked[f] = True
        masked[f, c] = False
    want = brute_force(a, b, start, end, masked)
    if not np.isfinite(want):
        return
    pins = tuple(Pin(f, c) for f, c in zip(frames, cols))
    got = align(a, _route(b), pins, AlignSettings(free_start=free_start, free_end=free_end))
    assert abs(got.cost_m - want) < 1e-9 * max(1.0, want)
    for p in pins:
        assert got.route_index[p.frame] == p.route_index


@settings(max_examples=60, deadline=None)
@given(n=st.integers(3, 16), m=st.integers(3, 12), seed=st.integers(0, 10_000), data=st.data())
def test_incremental_pin_edits_equal_the_infinite_cost_mask(n: int, m: int, seed: int, data: st.DataObject) -> None:
    """One Aligner, pins added and removed one at a time (answers may come from kept passes):
    every solve equals brute force over the masked matrix."""
    from navviz.errors import NavvizError
    from navviz.route.align import Aligner

    rng = np.random.default_rng(seed)
    a = np.cumsum(rng.normal(0, 1, (n, 2)), 0)
    b = a[np.linspace(0, n - 1, m).astype(int)] + rng.normal(0, 0.5, (m, 2))
    aligner = Aligner(a, _route(b), AlignSettings(free_start=True, free_end=True))
    aligner.solve()
    for _ in range(4):
        if aligner.pins and data.draw(st.booleans()):
            aligner.remove_pin(aligner.pins[0].frame)
        else:
            try:
                aligner.add_pin(Pin(data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, m - 1))))
            except NavvizError:
                continue
        pins = aligner.pins
        masked = np.zeros((n, m), bool)
        for p in pins:
            masked[p.frame] = True
            masked[p.frame, p.route_index] = False
        want = brute_force(a, b, (0, m - 1), (0, m - 1), masked)
        try:
            got = aligner.solve()
        except NavvizError:
            assert not np.isfinite(want)
            continue
        assert abs(got.cost_m - want) < 1e-9 * max(1.0, want)
