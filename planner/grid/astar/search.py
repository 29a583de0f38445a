"""Running the engine on a grid: input checks, budgets, statuses and paths in grid cells.

A grid is a boolean array, True = blocked, indexed in array order ((i, j) or (i, j, k)); cells
are given and returned in that order. `GridSearcher` pads and flattens a grid once and keeps its
work arrays, so many queries on one map pay the preparation once (`plan` is the one-shot form).
"""

from __future__ import annotations

import time

import numpy as np

from picksim.planner.budget import Budget, Status
from picksim.planner.grid.astar import engine, heap, heuristics
from picksim.planner.grid.astar.moves import CONNECTIVITIES, move_table
from picksim.planner.grid.astar.prune3d import prune_table
from picksim.planner.grid.astar.trace import trace
from picksim.planner.grid.astar.variants import Variant, get_variant
from picksim.planner.grid.result import GridResult

_CHUNK = 4096  # expansions between clock checks when a time budget is set
_NO_LIMIT = 2**62


class GridSearcher:
    """A* queries on one occupancy grid (2D: 4/8-connected; 3D: 6/26-connected).

    `unit_diagonals=True` (2D, 8-connected only) is pyastar2d's 8-connected grid instead of the
    Moving AI one: a diagonal costs 1 and may cut corners, h is Chebyshev. It exists to compare
    engines on the same graph; classic, angle-cosine (Euclidean h overestimates there) and
    pruned refuse it.
    """

    def __init__(
        self, blocked: np.ndarray, connectivity: int | None = None, unit_diagonals: bool = False
    ) -> None:
        blocked = np.asarray(blocked, dtype=bool)
        if blocked.ndim not in CONNECTIVITIES or blocked.size == 0:
            raise ValueError(f"a grid is a non-empty 2D or 3D array, got shape {blocked.shape}")
        self.ndim = blocked.ndim
        self.shape = blocked.shape
        self.connectivity = connectivity or CONNECTIVITIES[self.ndim][-1]
        if unit_diagonals and (self.ndim, self.connectivity) != (2, 8):
            raise ValueError("unit_diagonals needs a 2D, 8-connected grid")
        self.unit_diagonals = unit_diagonals
        # 3D pads by 2: the pruning table looks two cells away; 2D moves never look past 1
        self._pad = 1 if self.ndim == 2 else 2
        padded = (1,) * (3 - self.ndim) + tuple(n + 2 * self._pad for n in blocked.shape)
        if np.prod(padded) >= 2**31:
            raise ValueError(f"grid of shape {blocked.shape} is too large (2**31 cells)")
        free = np.zeros(padded, dtype=np.uint8)
        inner = (slice(None),) * (3 - self.ndim) + (slice(self._pad, -self._pad),) * self.ndim
        free[inner] = ~blocked.reshape(free[inner].shape)
        self.free = free.ravel()
        self._s1 = padded[2]
        self._s0 = padded[1] * padded[2]
        self._moves = move_table(self.ndim, self.connectivity, (self._s0, self._s1))
        self._prune: np.ndarray | None = None
        n = self.free.size
        self._g = np.full(n, np.inf)
        self._cell_state = np.full(n, engine.UNSEEN, dtype=np.uint8)
        self._touched = np.empty(n, dtype=np.int32)
        self._ntouched = 0
        self._parent = np.empty(n, dtype=np.int32)
        self._heap = np.empty(2 * max(64, n // 4), dtype=np.int64)
        self._state = np.zeros(4, dtype=np.int64)
        self._hp = np.zeros(8)  # heuristic parameters, filled by engine.begin
        self._plans: dict[Variant, tuple] = {}

    def _flat(self, cell: tuple[int, ...]) -> int:
        p = self._pad
        if self.ndim == 2:
            return (cell[0] + p) * self._s1 + cell[1] + p
        return (cell[0] + p) * self._s0 + (cell[1] + p) * self._s1 + cell[2] + p

    def check(self, start: tuple[int, ...], goal: tuple[int, ...]) -> str:
        """Why (start, goal) cannot be searched, or "" if it can."""
        return self._reason("start", start) or self._reason("goal", goal)

    def _reason(self, what: str, cell: tuple[int, ...]) -> str:
        cell = tuple(map(int, cell))
        if len(cell) != self.ndim:
            return f"{what} {cell} has {len(cell)} coordinates, the grid has {self.ndim}"
        for x, n in zip(cell, self.shape, strict=True):
            if x < 0 or x >= n:
                return f"{what} {cell} is outside the {'x'.join(map(str, self.shape))} grid"
        return "" if self.free[self._flat(cell)] else f"{what} {cell} is blocked"

    def _grow_heap(self) -> None:
        """Double OPEN's capacity, keeping its entries (lazy deletion can exceed the cell count)."""
        self._heap = np.concatenate([self._heap, np.empty_like(self._heap)])

    def _mode(self, variant: Variant) -> tuple[int, str]:
        if self.unit_diagonals:
            if variant.pruned or variant.heuristic == "euclidean":
                return -1, f"{variant.name} does not run with unit-cost diagonals"
            return engine.MODE_UNIT, ""
        if not variant.pruned:
            return engine.MODE_TABLE, ""
        if self.ndim == 2 and self.connectivity == 8:
            return engine.MODE_JPS, ""
        if self.ndim == 3 and self.connectivity == 26:
            if self._prune is None:
                self._prune = prune_table(self._moves)
            return engine.MODE_PRUNE, ""
        return -1, f"{variant.name} needs an 8-connected 2D or 26-connected 3D grid"

    def _int_key(self, mode: int, hkind: int, v: Variant) -> tuple[int, int]:
        """(hb, cb) of the one-word heap key when f, g and h are integers (2D, unit steps, tight
        h, w1 = w2 = 1, no angle term) and the key fits; (0, 0): the two-word heap."""
        unit_steps = mode == engine.MODE_UNIT or (mode == engine.MODE_TABLE and self.ndim == 2
                                                  and self.connectivity == 4)  # fmt: skip
        if not (unit_steps and hkind != heuristics.H_EUCLID and v.w1 == v.w2 == 1.0
                and v.omega == 0.0):  # fmt: skip
            return 0, 0
        rows, cols = self.shape
        h_max = max(rows, cols) - 1 if self.unit_diagonals else rows + cols - 2
        return heap.int_key_bits(self.free.size, h_max) or (0, 0)

    def _plan(self, v: Variant) -> tuple:
        """(mode, reason, heuristic kind, hb, cb, pruning table, label) of a variant on this
        grid, worked out once per variant (the per-query Python work is most of a small query)."""
        plan = self._plans.get(v)
        if plan is None:
            mode, reason = self._mode(v)
            tight = heuristics.H_MANHATTAN if self.connectivity in (4, 6) else heuristics.H_OCTILE
            tight = heuristics.H_CHEBYSHEV if self.unit_diagonals else tight
            hkind = heuristics.H_EUCLID if v.heuristic == "euclidean" else tight
            hb, cb = self._int_key(mode, hkind, v)
            prune = self._prune if mode == engine.MODE_PRUNE else _NO_PRUNE
            plan = self._plans[v] = (mode, reason, hkind, hb, cb, prune, v.label)
        return plan

    def _index(self, cell: tuple[int, ...]) -> int:
        """The flat index of `cell` if it is a free cell of the grid, else -1 (`check` says why)."""
        if len(cell) != self.ndim:
            return -1
        p = self._pad
        if self.ndim == 2:
            i, j = int(cell[0]), int(cell[1])
            if not (0 <= i < self.shape[0] and 0 <= j < self.shape[1]):
                return -1
            x = (i + p) * self._s1 + j + p
        else:
            i, j, k = int(cell[0]), int(cell[1]), int(cell[2])
            if not (0 <= i < self.shape[0] and 0 <= j < self.shape[1] and 0 <= k < self.shape[2]):
                return -1
            x = (i + p) * self._s0 + (j + p) * self._s1 + k + p
        return x if self.free[x] else -1

    def search(
        self,
        start: tuple[int, ...],
        goal: tuple[int, ...],
        variant: str | Variant = "pruned",
        budget: Budget | None = None,
    ) -> GridResult:
        """One query; never raises for bad cells or budgets, it says so in the result."""
        t0 = time.perf_counter()
        v = variant if isinstance(variant, Variant) else get_variant(variant)
        mode, reason, hkind, hb, cb, prune, label = self._plan(v)
        s, t = self._index(start), self._index(goal)
        if reason or s < 0 or t < 0 or (budget is not None and _check_budget(budget)):
            reason = reason or self.check(start, goal) or _check_budget(budget or _NO_BUDGET)
            return GridResult(Status.BAD_INPUT, variant=label, reason=reason)
        budget = budget or _NO_BUDGET
        hp = self._hp
        state = self._state
        m = self._moves
        left = _NO_LIMIT if budget.max_expansions is None else budget.max_expansions
        while True:
            chunk = left if budget.max_seconds is None else min(left, _CHUNK)
            before = state[1]
            code = engine.run(self.free, m.deltas, m.offsets, m.costs, m.sides, m.nsides, prune,
                              mode, self._s0, self._s1, t, hkind, hp, v.w1, v.w2,
                              v.reopen, self._g, self._parent, self._cell_state, self._heap,
                              self._touched, state, chunk, hb, cb, s, v.omega,
                              self._ntouched)  # fmt: skip
            s = -1  # begun: later calls resume
            self._ntouched = int(state[3])
            if code == engine.FOUND or code == engine.EXHAUSTED:
                break
            left -= int(state[1] - before)
            elapsed = time.perf_counter() - t0
            if code == engine.HEAP_FULL:
                self._grow_heap()
                continue
            if left <= 0 or (budget.max_seconds is not None and elapsed >= budget.max_seconds):
                return GridResult(Status.BUDGET_EXHAUSTED, expanded=int(state[1]),
                                  generated=int(state[2]), seconds=elapsed, variant=label,
                                  reason=f"budget used up after {int(state[1])} expansions "
                                  f"and {elapsed:.3g} s")  # fmt: skip
        if code == engine.EXHAUSTED:
            return GridResult(Status.NO_PATH, expanded=int(state[1]), generated=int(state[2]),
                              seconds=time.perf_counter() - t0, variant=label,
                              reason="the goal is not reachable from the start")  # fmt: skip
        path = trace(self._parent, t, self._s0, self._s1, self._pad)[:, 3 - self.ndim :]
        return GridResult(Status.SOLVED, path=path, cost=float(self._g[t]),
                          expanded=int(state[1]), generated=int(state[2]),
                          seconds=time.perf_counter() - t0, variant=label)  # fmt: skip


_NO_PRUNE = np.zeros((1, 1, 1, 2), dtype=np.int64)
_NO_BUDGET = Budget()


def _check_budget(budget: Budget) -> str:
    if budget.max_expansions is not None and budget.max_expansions < 0:
        return f"max_expansions must be >= 0, got {budget.max_expansions}"
    if budget.max_seconds is not None and not budget.max_seconds > 0:
        return f"max_seconds must be > 0, got {budget.max_seconds}"
    return ""


def plan(
    grid: np.ndarray,
    start: tuple[int, ...],
    goal: tuple[int, ...],
    variant: str | Variant = "pruned",
    connectivity: int | None = None,
    budget: Budget | None = None,
) -> GridResult:
    """One A* query on a grid (a boolean array or anything with a `.blocked` array)."""
    blocked = getattr(grid, "blocked", grid)
    return GridSearcher(blocked, connectivity).search(start, goal, variant, budget)
