"""Strict neighbour pruning for 26-connected 3D grids: the "pruned" variant in 3D.

Jump Point Search has no compact no-corner-cutting form in 3D, so the 3D variant prunes without
jumping. Having reached x from its parent p by move d, drop the move x -> x + e when some path
p -> x + e of one or two legal moves that avoids x is strictly shorter than d + e and all its cells
(and the cells it must not cut) are free. Such an edge lies on no optimal path (replacing p -> x ->
x + e by the shorter detour would beat the optimum), so A* with a consistent h stays optimal. The
gain is in generated nodes (5 to 10 of 26 moves survive in open space), not in expansions.
Measured (48^3, 10 random queries, vs octile): open space 17.5k -> 10.3k generated, 0.19 ->
0.15 ms; 20% obstacles 31.8k -> 25.4k generated but 0.94 -> 1.15 ms (the table checks cost more
than the pushes they save). Expansions are equal in both.

Layout, read by `successors.keep`: prune[1 + d, e, i] is alternative i for move e after move d:
[1, offsets of required-free cells relative to x ..., 0 padding]; a row starting with 0 ends the
list; row 0 (the start, which has no parent) prunes nothing.
"""

from __future__ import annotations

from functools import cache

import numpy as np

from picksim.planner.grid.astar.moves import MoveTable, move_table

_EPS = 1e-9


def _crossed(origin: int, move: int, table: MoveTable) -> set[int]:
    """Flat cells (relative to x) a move from `origin` needs free, its landing cell included."""
    cells = {origin + int(table.offsets[move])}
    cells.update(origin + int(s) for s in table.sides[move, : table.nsides[move]])
    return cells


def _alternatives(d: int, e: int, table: MoveTable) -> list[frozenset[int]]:
    """Required-cell sets of the detours p -> x + e that are strictly shorter than d then e."""
    p = -int(table.offsets[d])
    target = int(table.offsets[e])
    limit = table.costs[d] + table.costs[e] - _EPS
    found: list[frozenset[int]] = []
    for u in range(len(table.offsets)):
        q = p + int(table.offsets[u])
        if q == 0:
            continue
        if q == target and table.costs[u] < limit:
            found.append(frozenset(_crossed(p, u, table)))
            continue
        for w in range(len(table.offsets)):
            if q + int(table.offsets[w]) == target and table.costs[u] + table.costs[w] < limit:
                found.append(frozenset(_crossed(p, u, table) | _crossed(q, w, table)))
    # x itself is free (it is being expanded), p is free (it was), x + e is checked by the engine
    cleaned = {frozenset(c for c in cells if c not in (0, p, target)) for cells in found}
    minimal = [s for s in cleaned if not any(o < s for o in cleaned)]
    return sorted(minimal, key=lambda s: (len(s), sorted(s)))


def _build(table: MoveTable) -> np.ndarray:
    """The (1 + M, M, K, L) int64 pruning table for a move table (pure Python, ~150 ms)."""
    m = len(table.offsets)
    rows = {(d, e): _alternatives(d, e, table) for d in range(m) for e in range(m)}
    k = max(1, max(len(a) for a in rows.values()) + 1)
    width = 1 + max((len(s) for a in rows.values() for s in a), default=0) + 1
    out = np.zeros((1 + m, m, k, width), dtype=np.int64)
    for (d, e), alts in rows.items():
        for i, cells in enumerate(alts):
            out[1 + d, e, i, 0] = 1
            out[1 + d, e, i, 1 : 1 + len(cells)] = sorted(cells)
    return out


_REF_STRIDES = (25, 5)
"""Strides at which each cell within 2 of x along every axis has its own flat offset (base-5
digits -2..2); the table is built once at these and re-expressed at a grid's own strides."""


@cache
def _reference_table() -> np.ndarray:
    return _build(move_table(3, 26, _REF_STRIDES))


def _decode(offsets: np.ndarray) -> np.ndarray:
    """Reference flat offsets -> (n, 3) (a, b, c) deltas."""
    c = (offsets + 2) % 5 - 2
    rest = (offsets - c) // 5
    b = (rest + 2) % 5 - 2
    a = (rest - b) // 5
    return np.stack([a, b, c], axis=-1)


def prune_table(table: MoveTable) -> np.ndarray:
    """The (1 + M, M, K, L) int64 pruning table for a 26-connected 3D move table.

    Detours reach two cells from x along an axis, so the grid needs a padding of 2 (the searcher
    pads 3D grids so); with it, distinct cells have distinct flat offsets. The detour sets do not
    depend on the grid's shape, so they are found once (cached) and only their flat offsets are
    recomputed per grid.
    """
    ref = _reference_table()
    if len(table.offsets) != ref.shape[1] or not np.array_equal(
        table.deltas, move_table(3, 26, _REF_STRIDES).deltas
    ):
        return _build(table)
    index = {tuple(d): int(o) for d, o in zip(table.deltas, table.offsets, strict=True)}
    strides = np.array([index[(1, 0, 0)], index[(0, 1, 0)], 1], dtype=np.int64)
    out = ref.copy()
    cells = out[..., 1:]
    used = cells != 0
    cells[used] = _decode(cells[used]) @ strides
    return out
