"""Solving and caching the independent DTW blocks between pins.

A block is one DTW problem: trajectory rows [r0, r1), route columns [c0, c1], a start
window in row r0 and an end window in row r1 - 1 (absolute indices). ``BlockSolver``
answers a block, cheapest first:

1. from the cache, when the same block was solved before;
2. from a stored pass: a DP pass over a larger block with the same start (forward) or the
   same end (backward, on the reversed problem) holds the exact gamma of every cell it kept
   and a lower bound for every other cell, so a block that only moves the end (or the
   start) is answered by a lookup and a backtrack, when the bounds prove the lookup is the
   optimum (``dtw.store_answer``). A new pin splits a block into two such blocks;
3. by a new DP (forward, then backward with the forward bound), keeping both passes.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from navviz.route.dtw import PassStore, dtw, store_answer, store_path

_RESULTS_KEPT = 64  # solved blocks kept beyond the current ones
_STORE_BYTES = 96 * 2**20  # stored passes kept (least recently used dropped first)
# kept passes prune only above optimum + this share of the lower bound: a pin up to about
# 20 m off the DTW answer on a long drive is then answered without a new DP
_MARGIN_FRAC = 0.03


@dataclass(frozen=True)
class Block:
    """One independent DTW problem: rows [r0, r1), route columns [c0, c1], windows absolute."""

    r0: int
    r1: int
    c0: int
    c1: int
    start: tuple[int, int]
    end: tuple[int, int]


@dataclass(frozen=True)
class BlockResult:
    """Optimal path of a block: absolute column range per row, its cost and how it was found."""

    cost: float
    col_lo: np.ndarray
    col_hi: np.ndarray
    how: str  # "cache", "store" or "dp"


class BlockSolver:
    """Exact block answers over one trajectory and route, reusing earlier work."""

    def __init__(self, traj_xy: np.ndarray, route_xy: np.ndarray, row_min: np.ndarray, col_min: np.ndarray,
                 max_cells: int) -> None:
        self.traj, self.route = traj_xy, route_xy
        self.row_min, self.col_min, self.max_cells = row_min, col_min, max_cells
        self._results: OrderedDict[Block, BlockResult] = OrderedDict()
        # forward passes by (r0, c0, start lo) -> (store, r1, c1, start hi); backward passes
        # by (r1, c1, end hi) -> (store, r0, c0, end lo)
        self._fwd: OrderedDict[tuple, tuple[PassStore, int, int, int]] = OrderedDict()
        self._bwd: OrderedDict[tuple, tuple[PassStore, int, int, int]] = OrderedDict()

    def solve(self, b: Block) -> BlockResult:
        r = self._results.get(b)
        if r is not None:
            self._results.move_to_end(b)
            return BlockResult(r.cost, r.col_lo, r.col_hi, "cache")
        r = self._from_forward(b) or self._from_backward(b) or self._by_dp(b)
        self._results[b] = r
        return r

    def keep_only(self, current: set[Block]) -> None:
        """Drop old results beyond the cache size (the current blocks stay)."""
        while len(self._results) > len(current) + _RESULTS_KEPT:
            old = next(k for k in self._results if k not in current)
            del self._results[old]

    def _from_forward(self, b: Block) -> BlockResult | None:
        entry = self._fwd.get((b.r0, b.c0, b.start[0]))
        # same start cells within the block's columns; gamma up to column c only sees columns <= c
        if entry is None or entry[1] < b.r1 or entry[2] < b.c1 or b.start[1] != min(entry[3], b.c1):
            return None
        store = entry[0]
        row = b.r1 - 1 - b.r0
        ans = store_answer(store, row, (b.end[0] - b.c0, b.end[1] - b.c0))
        if ans is None:
            return None
        lo, hi = store_path(store, row, ans[1])
        return BlockResult(ans[0], lo + b.c0, hi + b.c0, "store")

    def _from_backward(self, b: Block) -> BlockResult | None:
        entry = self._bwd.get((b.r1, b.c1, b.end[1]))
        if entry is None or entry[1] > b.r0 or entry[2] > b.c0 or b.end[0] != max(entry[3], b.c0):
            return None
        store = entry[0]
        row = b.r1 - 1 - b.r0  # reversed rows: 0 is r1 - 1
        ans = store_answer(store, row, (b.c1 - b.start[1], b.c1 - b.start[0]))
        if ans is None:
            return None
        rlo, rhi = store_path(store, row, ans[1])
        return BlockResult(ans[0], (b.c1 - rhi)[::-1].copy(), (b.c1 - rlo)[::-1].copy(), "store")

    def _by_dp(self, b: Block) -> BlockResult:
        a, rt = self.traj[b.r0:b.r1], self.route[b.c0:b.c1 + 1]
        rmin, cmin = self.row_min[b.r0:b.r1], self.col_min[b.c0:b.c1 + 1]
        fwd = dtw(a, rt, (b.start[0] - b.c0, b.start[1] - b.c0), (b.end[0] - b.c0, b.end[1] - b.c0),
                  self.max_cells, rmin, cmin, keep=True, margin_frac=_MARGIN_FRAC)
        assert fwd.store is not None  # keep=True keeps the pass
        # the optimum is known now: the backward pass keeps what lies within the margin of it
        ub = min(fwd.store.ub, fwd.cost * (1 + 1e-9) + _MARGIN_FRAC * float(rmin.sum()))
        bwd = dtw(a[::-1], rt[::-1], (b.c1 - b.end[1], b.c1 - b.end[0]), (b.c1 - b.start[1], b.c1 - b.start[0]),
                  self.max_cells, rmin[::-1], cmin[::-1], keep=True, ub=ub)
        assert bwd.store is not None
        self._keep_store(self._fwd, (b.r0, b.c0, b.start[0]), (fwd.store, b.r1, b.c1, b.start[1]))
        self._keep_store(self._bwd, (b.r1, b.c1, b.end[1]), (bwd.store, b.r0, b.c0, b.end[0]))
        return BlockResult(fwd.cost, fwd.col_lo + b.c0, fwd.col_hi + b.c0, "dp")

    def _keep_store(self, stores: OrderedDict, key: tuple, entry: tuple[PassStore, int, int, int]) -> None:
        stores[key] = entry
        stores.move_to_end(key)
        total = lambda: sum(e[0].nbytes for e in self._fwd.values()) + sum(e[0].nbytes for e in self._bwd.values())  # noqa: E731
        while total() > _STORE_BYTES and len(stores) > 1:
            stores.popitem(last=False)
