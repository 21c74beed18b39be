"""Exact DTW of a trajectory to route points, with lower-bound pruning (numba).

The recursion is the paper's: gamma(i, j) = d(i, j) + min(gamma(i-1, j-1), gamma(i-1, j),
gamma(i, j-1)) with Euclidean d. The path may start anywhere in a window of row 0 and end
anywhere in a window of the last row (free start / free end; a pin or a break narrows a
window to one or two columns).

Why it is exact although it does not fill the whole (n, m) matrix: given an upper bound U
on the optimum, a cell (i, j) whose forward cost gamma(i, j) plus a lower bound on the cost
of any completion exceeds U cannot lie on an optimal path, so it is dropped (PrunedDTW with
an admissible completion bound). The completion bound is the larger of (a) the sum over the
rows still to come of each row's smallest distance to any route point of the block and (b)
without a free end, the same sum over the columns still to come. Every cell of an optimal
path keeps its true gamma (its prefix is optimal and, by induction, never pruned) and
gamma + completion <= optimum <= U, so the optimum survives. U is not guessed blindly: a
pass that finds a path proves it optimal; a pass that finds none proves U < optimum, and U
is raised and the pass repeated. Work and memory are the surviving cells only (about a
band of tens of route points around the answer on a drive that follows its route).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.spatial import cKDTree

from navviz.errors import NavvizError

_OK, _NO_PATH, _FULL = 0, 1, 2
# direction codes stored per surviving cell: where gamma(i, j) came from
_DIAG, _UP, _LEFT, _START, _NONE = 0, 1, 2, 3, 255


@dataclass(frozen=True)
class DtwResult:
    """An optimal warping path, given per trajectory row as the contiguous column range it
    visits: ``col_lo, col_hi: (n,) int64`` (inclusive). ``cost`` is the sum of d over the
    path's cells (metres); ``cells`` the matrix cells evaluated; ``passes`` the bound rounds."""

    cost: float
    col_lo: np.ndarray
    col_hi: np.ndarray
    cells: int
    passes: int


@numba.njit(cache=True, nogil=True)
def _dist(a: np.ndarray, b: np.ndarray, i: int, j: int) -> float:
    dx = a[i, 0] - b[j, 0]
    dy = a[i, 1] - b[j, 1]
    return np.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, nogil=True)
def _first_row(a, b, start_lo, start_hi, lb, ub, cur, dirs):  # noqa: ANN001, ANN202
    """Row 0: start in [start_lo, start_hi] or continue from the left. Returns (lo, hi, used)."""
    m = b.shape[0]
    lo, hi, used = -1, -1, 0
    for j in range(start_lo, m):
        best, code = np.inf, _NONE
        if j <= start_hi:
            best, code = 0.0, _START
        if j > start_lo and cur[j - 1] < best:
            best, code = cur[j - 1], _LEFT
        if best == np.inf:
            break
        f = best + _dist(a, b, 0, j)
        if f + max(lb[0, 1], lb[1, j + 1]) > ub:
            cur[j], dirs[used] = np.inf, _NONE
            used += 1
            if j >= start_hi:
                break
            continue
        cur[j], dirs[used] = f, code
        used += 1
        if lo < 0:
            lo = j
        hi = j
    return lo, hi, used


@numba.njit(cache=True, nogil=True)
def _pruned_pass(a, b, start_lo, start_hi, lb, ub, dirs, row_start, row_len, prev, cur, last):  # noqa: ANN001, ANN202
    """One pruned DP pass over all rows; the last row's gamma goes to ``last``.
    Returns (status, lo, hi, cells) with [lo, hi] the last row's surviving columns."""
    n, m, cap = a.shape[0], b.shape[0], dirs.shape[0]
    if m - start_lo > cap:
        return _FULL, -1, -1, 0
    lo, hi, used = _first_row(a, b, start_lo, start_hi, lb, ub, cur, dirs)
    row_start[0], row_len[0] = start_lo, used
    if lo < 0:
        return _NO_PATH, -1, -1, used
    for i in range(1, n):
        prev, cur = cur, prev
        plo, phi = lo, hi
        lo, hi = -1, -1
        base = used
        rowlb = lb[0, i + 1]
        for j in range(plo, m):
            if used >= cap:
                return _FULL, -1, -1, used
            best, code = np.inf, _NONE
            if j <= phi:
                best, code = prev[j], _UP
            if plo <= j - 1 <= phi and prev[j - 1] <= best:
                best, code = prev[j - 1], _DIAG
            if j > plo and cur[j - 1] < best:
                best, code = cur[j - 1], _LEFT
            if best == np.inf:
                if j > phi:
                    break
                cur[j], dirs[used] = np.inf, _NONE
                used += 1
                continue
            f = best + _dist(a, b, i, j)
            if f + max(rowlb, lb[1, j + 1]) > ub:
                cur[j], dirs[used] = np.inf, _NONE
                used += 1
                if j > phi:
                    break
                continue
            cur[j], dirs[used] = f, code
            used += 1
            if lo < 0:
                lo = j
            hi = j
        row_start[i], row_len[i] = plo, used - base
        if lo < 0:
            return _NO_PATH, -1, -1, used
    last[lo:hi + 1] = cur[lo:hi + 1]
    return _OK, lo, hi, used


@numba.njit(cache=True, nogil=True)
def _backtrack(dirs, row_start, row_len, n, j_end, col_lo, col_hi):  # noqa: ANN001, ANN202
    """Follow the direction codes from (n-1, j_end) back to the start cell."""
    offs = np.empty(n + 1, np.int64)
    offs[0] = 0
    for i in range(n):
        offs[i + 1] = offs[i] + row_len[i]
    i, j = n - 1, j_end
    col_hi[i] = j
    while True:
        code = dirs[offs[i] + j - row_start[i]]
        if code == _START:
            col_lo[i] = j
            return
        if code == _LEFT:
            j -= 1
            continue
        col_lo[i] = j
        i -= 1
        if code == _DIAG:
            j -= 1
        col_hi[i] = j


def _completion_bounds(traj_xy: np.ndarray, route_xy: np.ndarray, end_lo: int, use_cols: bool) -> np.ndarray:
    """(2, L) admissible bounds: row 0 [i] = sum of row minima of rows >= i (length n + 1,
    padded); row 1 [j] = sum of column minima of columns j..end_lo (0 past it or if unused)."""
    n, m = len(traj_xy), len(route_xy)
    width = max(n, m) + 2
    lb = np.zeros((2, width))
    row_min, _ = cKDTree(route_xy).query(traj_xy)
    lb[0, :n] = np.cumsum(row_min[::-1])[::-1]
    if use_cols:
        col_min, _ = cKDTree(traj_xy).query(route_xy[: end_lo + 1])
        lb[1, : end_lo + 1] = np.cumsum(col_min[::-1])[::-1]
    return lb


def dtw(
    traj_xy: np.ndarray,
    route_xy: np.ndarray,
    start: tuple[int, int] | None = None,
    end: tuple[int, int] | None = None,
    max_cells: int = 120_000_000,
) -> DtwResult:
    """Exact DTW of ``traj_xy: (n, 2)`` to ``route_xy: (m, 2)`` (metres).

    ``start`` / ``end``: inclusive column windows the path starts in (row 0) and ends in
    (row n-1); None means (0, 0) and (m-1, m-1), the classic fixed ends. ``max_cells``
    caps the one byte per surviving cell kept for the backtrack.
    """
    a = np.ascontiguousarray(traj_xy, dtype=np.float64)
    b = np.ascontiguousarray(route_xy, dtype=np.float64)
    n, m = len(a), len(b)
    if n < 1 or m < 1 or a.shape[1:] != (2,) or b.shape[1:] != (2,):
        raise NavvizError(f"dtw: expected (n>=1, 2) and (m>=1, 2) points, got {a.shape} and {b.shape}")
    s_lo, s_hi = start if start is not None else (0, 0)
    e_lo, e_hi = end if end is not None else (m - 1, m - 1)
    if not (0 <= s_lo <= s_hi < m and 0 <= e_lo <= e_hi < m and s_lo <= e_hi):
        raise NavvizError(f"dtw: windows start {start} / end {end} do not fit {m} route points")
    lb = _completion_bounds(a, b, e_lo, use_cols=e_lo > s_hi)
    full = n * (m - s_lo)
    cap = int(min(max_cells, full, max(4 * (n + m), 96 * n)))
    dirs = np.empty(cap, np.uint8)
    row_start, row_len = np.empty(n, np.int64), np.empty(n, np.int64)
    prev, cur, last = np.full(m, np.inf), np.full(m, np.inf), np.full(m, np.inf)
    base = lb[0, 0]
    slack = max(1.0, 0.01 * base)
    cells = 0
    for passes in range(1, 60):
        ub = (base + slack) * (1 + 1e-9) + 1e-9
        status, lo, hi, used = _pruned_pass(a, b, s_lo, s_hi, lb, ub, dirs, row_start, row_len, prev, cur, last)
        cells += used
        if status == _FULL:
            if cap >= min(max_cells, full):
                raise NavvizError(f"dtw: more than {max_cells} cells survive pruning ({n} x {m}); "
                                  "is the trajectory far from the route?")
            cap = int(min(max_cells, full, 2 * cap))
            dirs = np.empty(cap, np.uint8)
            continue
        if status == _OK:
            lo_e, hi_e = max(lo, e_lo), min(hi, e_hi)
            if lo_e <= hi_e and np.isfinite(last[lo_e:hi_e + 1]).any():
                j_end = lo_e + int(np.argmin(last[lo_e:hi_e + 1]))
                col_lo, col_hi = np.empty(n, np.int64), np.empty(n, np.int64)
                _backtrack(dirs, row_start, row_len, n, j_end, col_lo, col_hi)
                return DtwResult(float(last[j_end]), col_lo, col_hi, cells, passes)
        slack *= 4.0
    raise NavvizError("dtw: no warping path found (inconsistent windows?)")
