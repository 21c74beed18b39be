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

from navviz.errors import NavvizError

_OK, _NO_PATH, _FULL = 0, 1, 2
# direction codes stored per surviving cell: where gamma(i, j) came from
_DIAG, _UP, _LEFT, _START, _NONE = 0, 1, 2, 3, 255


@dataclass(frozen=True)
class PassStore:
    """The surviving cells of one successful pruned pass, row by row (cells of row i are
    columns ``row_start[i] ..`` in ``dirs`` / ``vals`` from ``offs[i]``). Every surviving
    gamma is exact, and every other cell x has gamma(x) > ub - completion(x) (see the
    module docstring), so sub-problems with the same start can be answered from it."""

    dirs: np.ndarray
    vals: np.ndarray
    row_start: np.ndarray
    row_len: np.ndarray
    offs: np.ndarray
    row_lb: np.ndarray
    col_lb: np.ndarray
    ub: float

    @property
    def nbytes(self) -> int:
        return int(self.dirs.nbytes + self.vals.nbytes + 3 * self.row_start.nbytes + self.row_lb.nbytes)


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
    store: PassStore | None = None  # with keep=True: the pass, for answering sub-problems


@numba.njit(cache=True, nogil=True)
def _first_row(a, b, start_lo, start_hi, row_lb, col_lb, ub, cur, dirs, vals, keep):  # noqa: ANN001, ANN202
    """Row 0: start in [start_lo, start_hi] or continue from the left. Returns (lo, hi, used)."""
    m = b.shape[0]
    lo, hi, used = -1, -1, 0
    ax, ay, rlb = a[0, 0], a[0, 1], row_lb[1]
    for j in range(start_lo, m):
        best, code = np.inf, _NONE
        if j <= start_hi:
            best, code = 0.0, _START
        if j > start_lo and cur[j - 1] < best:
            best, code = cur[j - 1], _LEFT
        if best == np.inf:
            break
        dx, dy = ax - b[j, 0], ay - b[j, 1]
        f = best + np.sqrt(dx * dx + dy * dy)
        if f + max(rlb, col_lb[j + 1]) > ub:
            cur[j] = np.inf
            dirs[used] = _NONE
            if keep:
                vals[used] = np.inf
            used += 1
            if j >= start_hi:
                break
            continue
        cur[j] = f
        dirs[used] = code
        if keep:
            vals[used] = f
        used += 1
        if lo < 0:
            lo = j
        hi = j
    return lo, hi, used


@numba.njit(cache=True, nogil=True)
def _pruned_pass(a, b, start_lo, start_hi, row_lb, col_lb, ub, dirs, vals, keep, row_start, row_len, buf0, buf1,  # noqa: ANN001, ANN202
                 last):
    """One pruned DP pass over all rows; the last row's gamma goes to ``last``.
    With ``keep`` the gamma of every cell goes to ``vals`` (inf where pruned).
    Returns (status, lo, hi, cells) with [lo, hi] the last row's surviving columns."""
    n, m, cap = a.shape[0], b.shape[0], dirs.shape[0]
    if m - start_lo > cap:
        return _FULL, -1, -1, 0
    cur, prev = buf0, buf1
    lo, hi, used = _first_row(a, b, start_lo, start_hi, row_lb, col_lb, ub, cur, dirs, vals, keep)
    row_start[0], row_len[0] = start_lo, used
    if lo < 0:
        return _NO_PATH, -1, -1, used
    for i in range(1, n):
        prev, cur = cur, prev
        plo, phi = lo, hi
        lo, hi = -1, -1
        base = used
        rlb = row_lb[i + 1]
        ax, ay = a[i, 0], a[i, 1]
        left = np.inf  # gamma(i, j - 1)
        diag = np.inf  # gamma(i - 1, j - 1)
        for j in range(plo, m):
            if used >= cap:
                return _FULL, -1, -1, used
            up = prev[j] if j <= phi else np.inf
            best, code = up, _UP
            if diag <= best:
                best, code = diag, _DIAG
            if left < best:
                best, code = left, _LEFT
            diag = up
            if best == np.inf:
                if j > phi:
                    break
                cur[j] = np.inf
                dirs[used] = _NONE
                if keep:
                    vals[used] = np.inf
                used += 1
                left = np.inf
                continue
            dx, dy = ax - b[j, 0], ay - b[j, 1]
            f = best + np.sqrt(dx * dx + dy * dy)
            lbj = col_lb[j + 1]
            if f + (rlb if rlb > lbj else lbj) > ub:
                cur[j] = np.inf
                dirs[used] = _NONE
                if keep:
                    vals[used] = np.inf
                used += 1
                left = np.inf
                if j > phi:
                    break
                continue
            cur[j] = f
            dirs[used] = code
            if keep:
                vals[used] = f
            used += 1
            left = f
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


@numba.njit(cache=True, nogil=True)
def _grid_nearest(q, pts, cell_m):  # noqa: ANN001, ANN202
    """(len(q),) exact distance from each query point to its nearest point of ``pts``,
    searching rings of a uniform grid of ``cell_m`` cells until no closer point can exist."""
    x0, y0 = pts[:, 0].min(), pts[:, 1].min()
    nx = int((pts[:, 0].max() - x0) / cell_m) + 1
    ny = int((pts[:, 1].max() - y0) / cell_m) + 1
    cell = np.empty(pts.shape[0], np.int64)
    for k in range(pts.shape[0]):
        cell[k] = int((pts[k, 1] - y0) / cell_m) * nx + int((pts[k, 0] - x0) / cell_m)
    order = np.argsort(cell)
    start = np.zeros(nx * ny + 1, np.int64)
    for k in range(pts.shape[0]):
        start[cell[k] + 1] += 1
    for c in range(nx * ny):
        start[c + 1] += start[c]
    out = np.empty(q.shape[0])
    for i in range(q.shape[0]):
        qx, qy = q[i, 0], q[i, 1]
        cx = min(max(int(np.floor((qx - x0) / cell_m)), 0), nx - 1)
        cy = min(max(int(np.floor((qy - y0) / cell_m)), 0), ny - 1)
        best = np.inf
        r = 0
        while True:
            for gy in range(max(cy - r, 0), min(cy + r, ny - 1) + 1):
                edge = gy == cy - r or gy == cy + r
                step = 1 if edge else 2 * r
                gx = cx - r
                while gx <= cx + r:
                    if 0 <= gx < nx:
                        c = gy * nx + gx
                        for k in range(start[c], start[c + 1]):
                            p = order[k]
                            d = (qx - pts[p, 0]) ** 2 + (qy - pts[p, 1]) ** 2
                            if d < best:
                                best = d
                    gx += step if step > 0 else 1
            # every point not yet seen is at least r cells away from the query's cell
            if best <= (r * cell_m) ** 2 or (r > nx and r > ny):
                break
            r += 1
        out[i] = np.sqrt(best)
    return out


def nearest_distance(query_xy: np.ndarray, points_xy: np.ndarray) -> np.ndarray:
    """(n,) exact Euclidean distance from each of ``query_xy: (n, 2)`` to the nearest of
    ``points_xy: (m, 2)`` (a uniform-grid search; O(n) for points along a route)."""
    q = np.ascontiguousarray(query_xy, dtype=np.float64)
    p = np.ascontiguousarray(points_xy, dtype=np.float64)
    span = float(max(np.ptp(p[:, 0]), np.ptp(p[:, 1]), 1e-6))
    seg = np.linalg.norm(np.diff(p, axis=0), axis=1) if len(p) > 1 else np.array([1.0])
    cell_m = max(4.0 * float(np.median(seg)), span / 512.0, 1e-3)
    return _grid_nearest(q, p, cell_m)


def _completion_bounds(traj_xy: np.ndarray, route_xy: np.ndarray, end_lo: int, use_cols: bool,
                       row_min: np.ndarray | None = None, col_min: np.ndarray | None = None) -> np.ndarray:
    """(2, L) admissible bounds: row 0 [i] = sum of row minima of rows >= i (length n + 1,
    padded); row 1 [j] = sum of column minima of columns j..end_lo (0 past it or if unused).
    ``row_min`` / ``col_min`` may be given (any lower bounds of the true minima are valid)."""
    n, m = len(traj_xy), len(route_xy)
    width = max(n, m) + 2
    lb = np.zeros((2, width))
    if row_min is None:
        row_min = nearest_distance(traj_xy, route_xy)
    lb[0, :n] = np.cumsum(row_min[::-1])[::-1]
    if use_cols:
        if col_min is None:
            col_min = nearest_distance(route_xy[: end_lo + 1], traj_xy)
        lb[1, : end_lo + 1] = np.cumsum(col_min[: end_lo + 1][::-1])[::-1]
    return lb


@numba.njit(cache=True, nogil=True)
def _greedy_cost(a, b, s_lo, s_hi, e_lo, e_hi):  # noqa: ANN001, ANN202
    """Cost of one feasible warping path (cheapest next step each time): an upper bound."""
    n = a.shape[0]
    j, best = s_lo, np.inf
    for c in range(s_lo, min(s_hi, e_hi) + 1):
        v = np.sqrt((a[0, 0] - b[c, 0]) ** 2 + (a[0, 1] - b[c, 1]) ** 2)
        if v < best:
            best, j = v, c
    i, cost = 0, best
    while i < n - 1:
        up = np.sqrt((a[i + 1, 0] - b[j, 0]) ** 2 + (a[i + 1, 1] - b[j, 1]) ** 2)
        if j + 1 <= e_hi:
            dg = np.sqrt((a[i + 1, 0] - b[j + 1, 0]) ** 2 + (a[i + 1, 1] - b[j + 1, 1]) ** 2)
            lf = np.sqrt((a[i, 0] - b[j + 1, 0]) ** 2 + (a[i, 1] - b[j + 1, 1]) ** 2)
            if dg <= up and dg <= lf:
                i, j, cost = i + 1, j + 1, cost + dg
                continue
            if lf < up:
                j, cost = j + 1, cost + lf
                continue
        i, cost = i + 1, cost + up
    while j < e_lo:
        j += 1
        cost += np.sqrt((a[i, 0] - b[j, 0]) ** 2 + (a[i, 1] - b[j, 1]) ** 2)
    return cost


def _make_store(dirs: np.ndarray, vals: np.ndarray, row_start: np.ndarray, row_len: np.ndarray, lb: np.ndarray,
                bound: float) -> PassStore:
    offs = np.concatenate([[0], np.cumsum(row_len)])
    return PassStore(dirs[:offs[-1]].copy(), vals[:offs[-1]].copy(), row_start.copy(), row_len.copy(), offs,
                     lb[0].copy(), lb[1].copy(), bound)


def _check_inputs(a: np.ndarray, b: np.ndarray, start: tuple[int, int] | None,
                  end: tuple[int, int] | None) -> tuple[int, int, int, int]:
    """The windows as (s_lo, s_hi, e_lo, e_hi); raises NavvizError on bad shapes or windows."""
    n, m = len(a), len(b)
    if n < 1 or m < 1 or a.shape[1:] != (2,) or b.shape[1:] != (2,):
        raise NavvizError(f"dtw: expected (n>=1, 2) and (m>=1, 2) points, got {a.shape} and {b.shape}")
    s_lo, s_hi = start if start is not None else (0, 0)
    e_lo, e_hi = end if end is not None else (m - 1, m - 1)
    if not (0 <= s_lo <= s_hi < m and 0 <= e_lo <= e_hi < m and s_lo <= e_hi):
        raise NavvizError(f"dtw: windows start {start} / end {end} do not fit {m} route points")
    return int(s_lo), int(s_hi), int(e_lo), int(e_hi)


def dtw(
    traj_xy: np.ndarray,
    route_xy: np.ndarray,
    start: tuple[int, int] | None = None,
    end: tuple[int, int] | None = None,
    max_cells: int = 120_000_000,
    row_min: np.ndarray | None = None,
    col_min: np.ndarray | None = None,
    keep: bool = False,
    ub: float | None = None,
    margin_frac: float = 0.0,
) -> DtwResult:
    """Exact DTW of ``traj_xy: (n, 2)`` to ``route_xy: (m, 2)`` (metres).

    ``start`` / ``end``: inclusive column windows the path starts in (row 0) and ends in
    (row n-1); None means (0, 0) and (m-1, m-1), the classic fixed ends. ``max_cells``
    caps the one byte per surviving cell kept for the backtrack. ``row_min: (n,)`` /
    ``col_min: (m,)``: optional lower bounds of each row's / column's smallest distance
    (e.g. computed once over a larger problem), saving the nearest-point search.
    ``keep``: also return the pass (``store``) so sub-problems can be answered without a new
    DP; ``ub``: prune with this bound on the optimum instead of the greedy one (it must hold);
    ``margin_frac``: prune only above the bound plus this fraction of the lower bound, so a
    kept pass also answers sub-problems whose optimum is that much worse (pins).
    """
    a = np.ascontiguousarray(traj_xy, dtype=np.float64)
    b = np.ascontiguousarray(route_xy, dtype=np.float64)
    n, m = len(a), len(b)
    s_lo, s_hi, e_lo, e_hi = _check_inputs(a, b, start, end)
    lb = _completion_bounds(a, b, e_lo, e_lo > s_hi, row_min, col_min)
    full = n * (m - s_lo)
    cap = int(min(max_cells, full, max(4 * (n + m), 96 * n)))
    dirs = np.empty(cap, np.uint8)
    vals = np.empty(cap if keep else 1)
    row_start, row_len = np.empty(n, np.int64), np.empty(n, np.int64)
    prev, cur, last = np.full(m, np.inf), np.full(m, np.inf), np.full(m, np.inf)
    base = lb[0, 0]
    greedy = float(_greedy_cost(a, b, s_lo, s_hi, e_lo, e_hi))  # a feasible path: the optimum is below
    # first try a third of the way from the lower to the upper bound (fewer cells); the
    # greedy bound itself is certain to succeed
    margin = margin_frac * base
    if ub is None:  # a third, two thirds, all of the way to the greedy bound (sure to succeed)
        bounds = [base + (greedy - base) * f + margin for f in (1 / 3, 2 / 3, 1.0)]
    else:
        bounds = [ub, max(ub, greedy)]
    cells, passes, k = 0, 0, 0
    while k < len(bounds):
        passes += 1
        bound = bounds[k] * (1 + 1e-9) + 1e-9
        status, lo, hi, used = _pruned_pass(a, b, s_lo, s_hi, lb[0], lb[1], bound, dirs, vals, keep, row_start,
                                            row_len, prev, cur, last)
        cells += used
        if status == _FULL:  # more cells survive than the buffer holds: grow it, same bound
            if cap >= min(max_cells, full):
                raise NavvizError(f"dtw: more than {max_cells} cells survive pruning ({n} x {m}); "
                                  "is the trajectory far from the route?")
            cap = int(min(max_cells, full, 2 * cap))
            dirs, vals = np.empty(cap, np.uint8), np.empty(cap if keep else 1)
            continue
        lo_e, hi_e = max(lo, e_lo), min(hi, e_hi)
        if status == _OK and lo_e <= hi_e and np.isfinite(last[lo_e:hi_e + 1]).any():
            j_end = lo_e + int(np.argmin(last[lo_e:hi_e + 1]))
            col_lo, col_hi = np.empty(n, np.int64), np.empty(n, np.int64)
            _backtrack(dirs, row_start, row_len, n, j_end, col_lo, col_hi)
            store = _make_store(dirs, vals, row_start, row_len, lb, bound) if keep else None
            return DtwResult(float(last[j_end]), col_lo, col_hi, cells, passes, store)
        k += 1  # no path under this bound: the optimum is above it
    raise NavvizError("dtw: no warping path found (inconsistent windows?)")


def store_answer(store: PassStore, row: int, window: tuple[int, int]) -> tuple[float, int] | None:
    """The exact optimum over end cells (``row``, ``window[0]..window[1]``) of the stored
    pass's problem, as (gamma, column), or None when pruning leaves it uncertain."""
    best, best_j, bound = np.inf, -1, np.inf
    r0, rl, off = int(store.row_start[row]), int(store.row_len[row]), int(store.offs[row])
    for j in range(window[0], window[1] + 1):
        k = j - r0
        v = store.vals[off + k] if 0 <= k < rl else np.inf
        if np.isfinite(v):
            if v < best:
                best, best_j = float(v), j
        else:  # not kept: its true gamma exceeds ub minus its completion bound
            bound = min(bound, store.ub - max(store.row_lb[row + 1], store.col_lb[j + 1]))
    if best_j < 0 or best > bound:
        return None
    return best, best_j


def store_path(store: PassStore, row: int, col: int) -> tuple[np.ndarray, np.ndarray]:
    """The stored optimal path to cell (row, col): per-row column ranges for rows 0..row."""
    col_lo, col_hi = np.empty(row + 1, np.int64), np.empty(row + 1, np.int64)
    _backtrack(store.dirs, store.row_start, store.row_len, row + 1, col, col_lo, col_hi)
    return col_lo, col_hi
