"""The one compiled A* engine that every variant runs; variants differ only in their arguments.

f = w1 * g + w2 * (h + omega * (1 - cos(theta))) (see `heuristics`). Successors come from the
2D neighbour rule (or its pyastar2d form), from jump-point scans (2D), or from the move table,
optionally filtered by a pruning table (3D). CLOSED is final except with `reopen` (the
angle-cosine variant). A call runs at most `max_exp` expansions and keeps all its state in the
arrays it is given, so the caller can check a wall-clock budget (numba cannot read the clock) or
grow a full heap between calls, then call again to resume.

Numba's `cache=True` keys each cached function to its own file: after editing a helper module
(heap, jps, heuristics, successors) delete planner/astar/__pycache__/*.nb[ci], or the loops here
keep running the old helper. Fresh clones and CI compile from scratch (about 10 s).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from picksim.planner.grid.astar import heap, jps
from picksim.planner.grid.astar.heuristics import (
    H_CHEBYSHEV,
    heuristic,
    heuristic_2d,
    heuristic_abc,
    octile,
)
from picksim.planner.grid.astar.successors import move_index, table

MODE_TABLE, MODE_JPS, MODE_PRUNE, MODE_UNIT = 0, 1, 2, 3
RUNNING, FOUND, EXHAUSTED, HEAP_FULL, BUDGET = 0, 1, 2, 3, 4
UNSEEN, OPEN, CLOSED = 0, 1, 2

_CELL = 0xFFFFFFFF
SQRT2 = np.sqrt(2.0)
# 2D moves (db, dc): four axis moves, then four diagonals and the axis moves they must not cut;
# written into the loop rather than a successor buffer (measured 20-35% faster)
_DB = np.array([0, 0, 1, -1, 1, 1, -1, -1])
_DC = np.array([1, -1, 0, 0, 1, -1, 1, -1])
_SIDE_A = np.array([0, 0, 0, 0, 2, 2, 3, 3])
_SIDE_B = np.array([0, 0, 0, 0, 0, 1, 0, 1])
# Each loop below writes out the same "select the next node" block (pop stale entries, stop on
# empty / full heap, goal or budget). Factored into an njit helper returning (code, node, size) it
# measured 1.9x -> 1.45x of pyastar2d on 1024^2 4-connected maps (scripts/bench_grid.py, 3 runs
# each, inline="always" or not), so the copies stay.


@njit(cache=True)
def run(free, deltas, offsets, costs, sides, nsides, prune, mode, s0, s1, goal, hk, hp, w1, w2,
        reopen, g, parent, cell_state, h, touched, state, max_exp, hb, cb, start, omega,
        ntouched):  # fmt: skip
    """Expand up to max_exp nodes; state = [heap size, expanded, generated, touched].

    start >= 0: a new search, `begin` it first (one call instead of two: each call from Python
    costs about 1.5 us); start < 0: resume the one in the arrays.

    cb > 0: OPEN is the one-word heap with (hb, cb) key bits (`heap.int_key_bits`; 2D
    4-connected or unit-diagonal grids, w1 = w2 = 1, no angle term), else the two-word heap;
    every call of one search passes the same (hb, cb).

    Each successor rule has its own copy of the loop (the same pop and relax steps, written out
    in each): one loop holding every rule, or the steps as functions, ran 1.2-1.6x slower,
    measured, so the copies are deliberate.
    """
    if start >= 0:
        begin(g, cell_state, touched, ntouched, parent, h, start, goal, hk, hp, omega, w2, s0, s1,
              state, hb, cb)  # fmt: skip
    if mode == MODE_JPS:
        return _loop_jps(free, s1, goal, hk, hp, w1, w2, reopen, g, parent, cell_state, h,
                         touched, state, max_exp)  # fmt: skip
    if s0 >= free.shape[0] and offsets.shape[0] in (4, 8):
        diag = 0 if offsets.shape[0] == 4 else (2 if mode == MODE_UNIT else 1)
        if cb > 0:
            return _loop_grid2d_int(free, s1, diag == 2, goal, hk, hp, g, parent, cell_state, h,
                                    touched, state, max_exp, hb, cb)  # fmt: skip
        return _loop_grid2d(free, s1, diag, goal, hk, hp, w1, w2, reopen, g,
                            parent, cell_state, h, touched, state, max_exp)  # fmt: skip
    return _loop_table(free, deltas, offsets, costs, sides, nsides, prune, mode == MODE_PRUNE,
                       s0, s1, goal, hk, hp, w1, w2, reopen, g, parent, cell_state, h,
                       touched, state, max_exp)  # fmt: skip


@njit(cache=True)
def _buffers():
    """Successor scratch: cell, step cost, (a, b, c), and a box for f's bits."""
    return (np.empty(32, dtype=np.int64), np.empty(32, dtype=np.float64),
            np.empty((32, 3), dtype=np.int64), np.empty(1, dtype=np.float64))  # fmt: skip


@njit(cache=True)
def _loop_grid2d(free, s1, diag, goal, hk, hp, w1, w2, reopen, g, parent, cell_state, h,
                 touched, state, max_exp):  # fmt: skip
    size, expanded, generated, ntouched = state[0], state[1], state[2], state[3]
    fbox = np.empty(1, dtype=np.float64)
    fbits = fbox.view(np.int64)  # f >= 0, so its bits order like the float
    offs = _DB * s1 + _DC
    cost = np.full(8, 1.0)
    cost[4:] = SQRT2 if diag == 1 else 1.0
    moves = 4 if diag == 0 else 8
    while True:
        code = RUNNING
        node = -1
        while True:
            if size == 0:
                code = EXHAUSTED
                break
            if size + 32 > h.shape[0] // 2:
                code = HEAP_FULL
                break
            node = h[1] & _CELL
            if cell_state[node] == CLOSED:
                size = heap.pop(h, size)
                continue
            if node == goal:
                code = FOUND
                break
            if expanded - state[1] == max_exp:
                code = BUDGET
                break
            cell_state[node] = CLOSED
            size = heap.pop(h, size)
            break
        if code != RUNNING:
            state[0], state[1], state[2], state[3] = size, expanded, generated, ntouched
            return code
        expanded += 1
        b0 = node // s1
        c0 = node - b0 * s1
        gx = g[node]
        for m in range(moves):
            nb = node + offs[m]
            if free[nb] == 0:
                continue
            if m >= 4 and diag == 1:  # a diagonal may not cut a corner
                if free[node + offs[_SIDE_A[m]]] == 0 or free[node + offs[_SIDE_B[m]]] == 0:
                    continue
            ng = gx + cost[m]
            seen = cell_state[nb]
            if ng >= g[nb] or (seen == CLOSED and not reopen):
                continue
            if seen == UNSEEN:
                touched[ntouched] = nb
                ntouched += 1
            cell_state[nb] = OPEN
            g[nb] = ng
            parent[nb] = node
            hv = heuristic_2d(b0 + _DB[m], c0 + _DC[m], hk, hp)
            fbox[0] = w1 * ng + w2 * hv
            size = heap.push(h, size, fbits[0], heap.tie(ng, nb))
            generated += 1


@njit(cache=True)
def _loop_grid2d_int(free, s1, unit, goal, hk, hp, g, parent, cell_state, h, touched, state,
                     max_exp, hb, cb):  # fmt: skip
    """`_loop_grid2d` for unit steps and an integer h (Manhattan, or Chebyshev with unit
    diagonals that may cut corners), f = g + h: OPEN is the one-word heap."""
    size, expanded, generated, ntouched = state[0], state[1], state[2], state[3]
    offs = _DB * s1 + _DC
    moves = 8 if unit else 4
    chebyshev = hk == H_CHEBYSHEV
    gb = np.int64(hp[1])
    gc = np.int64(hp[2])
    cmask = (np.int64(1) << cb) - 1
    fshift = hb + cb
    while True:
        code = RUNNING
        node = -1
        while True:
            if size == 0:
                code = EXHAUSTED
                break
            if size + 32 > h.shape[0]:
                code = HEAP_FULL
                break
            node = cmask - (h[0] & cmask)
            if cell_state[node] == CLOSED:
                size = heap.pop1(h, size)
                continue
            if node == goal:
                code = FOUND
                break
            if expanded - state[1] == max_exp:
                code = BUDGET
                break
            cell_state[node] = CLOSED
            size = heap.pop1(h, size)
            break
        if code != RUNNING:
            state[0], state[1], state[2], state[3] = size, expanded, generated, ntouched
            return code
        expanded += 1
        b0 = node // s1
        c0 = node - b0 * s1
        gx = g[node]
        gi = np.int64(gx) + 1
        ng = gx + 1.0
        for m in range(moves):
            nb = node + offs[m]
            if free[nb] == 0:
                continue
            seen = cell_state[nb]
            if ng >= g[nb] or seen == CLOSED:
                continue
            if seen == UNSEEN:
                touched[ntouched] = nb
                ntouched += 1
            cell_state[nb] = OPEN
            g[nb] = ng
            parent[nb] = node
            db = abs(gb - b0 - _DB[m])
            dc = abs(gc - c0 - _DC[m])
            hv = max(db, dc) if chebyshev else db + dc
            key = ((gi + hv) << fshift) | (hv << cb) | (cmask - nb)
            size = heap.push1(h, size, key)
            generated += 1


@njit(cache=True)
def _loop_jps(free, s1, goal, hk, hp, w1, w2, reopen, g, parent, cell_state, h, touched,
              state, max_exp):  # fmt: skip
    size, expanded, generated, ntouched = state[0], state[1], state[2], state[3]
    sn, sg, sabc, fbox = _buffers()
    fbits = fbox.view(np.int64)  # f >= 0, so its bits order like the float
    while True:
        code = RUNNING
        node = -1
        while True:
            if size == 0:
                code = EXHAUSTED
                break
            if size + 32 > h.shape[0] // 2:
                code = HEAP_FULL
                break
            node = h[1] & _CELL
            if cell_state[node] == CLOSED:
                size = heap.pop(h, size)
                continue
            if node == goal:
                code = FOUND
                break
            if expanded - state[1] == max_exp:
                code = BUDGET
                break
            cell_state[node] = CLOSED
            size = heap.pop(h, size)
            break
        if code != RUNNING:
            state[0], state[1], state[2], state[3] = size, expanded, generated, ntouched
            return code
        expanded += 1
        b0 = node // s1
        c0 = node - b0 * s1
        count = jps.successors(free, node, np.int64(parent[node]), s1, goal, sn)
        for m in range(count):
            b = sn[m] // s1
            c = sn[m] - b * s1
            sabc[m, 0], sabc[m, 1], sabc[m, 2] = 0, b, c
            sg[m] = octile(0, abs(b - b0), abs(c - c0))
        gx = g[node]
        for m in range(count):
            nb = sn[m]
            ng = gx + sg[m]
            seen = cell_state[nb]
            if ng >= g[nb] or (seen == CLOSED and not reopen):
                continue
            if seen == UNSEEN:
                touched[ntouched] = nb
                ntouched += 1
            cell_state[nb] = OPEN
            g[nb] = ng
            parent[nb] = node
            fbox[0] = w1 * ng + w2 * heuristic_2d(sabc[m, 1], sabc[m, 2], hk, hp)
            size = heap.push(h, size, fbits[0], heap.tie(ng, nb))
            generated += 1


@njit(cache=True)
def _loop_table(free, deltas, offsets, costs, sides, nsides, prune, pruned, s0, s1, goal,
                hk, hp, w1, w2, reopen, g, parent, cell_state, h, touched, state,
                max_exp):  # fmt: skip
    size, expanded, generated, ntouched = state[0], state[1], state[2], state[3]
    sn, sg, sabc, fbox = _buffers()
    fbits = fbox.view(np.int64)  # f >= 0, so its bits order like the float
    while True:
        code = RUNNING
        node = -1
        while True:
            if size == 0:
                code = EXHAUSTED
                break
            if size + 32 > h.shape[0] // 2:
                code = HEAP_FULL
                break
            node = h[1] & _CELL
            if cell_state[node] == CLOSED:
                size = heap.pop(h, size)
                continue
            if node == goal:
                code = FOUND
                break
            if expanded - state[1] == max_exp:
                code = BUDGET
                break
            cell_state[node] = CLOSED
            size = heap.pop(h, size)
            break
        if code != RUNNING:
            state[0], state[1], state[2], state[3] = size, expanded, generated, ntouched
            return code
        expanded += 1
        a0 = node // s0
        b0 = (node - a0 * s0) // s1
        c0 = node - a0 * s0 - b0 * s1
        row = 0
        if pruned and parent[node] >= 0:
            row = 1 + move_index(node - parent[node], offsets)
        count = table(free, node, a0, b0, c0, deltas, offsets, costs, sides, nsides,
                            prune, row, sn, sg, sabc)  # fmt: skip
        gx = g[node]
        for m in range(count):
            nb = sn[m]
            ng = gx + sg[m]
            seen = cell_state[nb]
            if ng >= g[nb] or (seen == CLOSED and not reopen):
                continue
            if seen == UNSEEN:
                touched[ntouched] = nb
                ntouched += 1
            cell_state[nb] = OPEN
            g[nb] = ng
            parent[nb] = node
            fbox[0] = w1 * ng + w2 * heuristic_abc(sabc[m, 0], sabc[m, 1], sabc[m, 2], hk, hp)
            size = heap.push(h, size, fbits[0], heap.tie(ng, nb))
            generated += 1


@njit(cache=True)
def begin(g, cell_state, touched, ntouched, parent, h, start, goal, hk, hp, omega, w2, s0, s1,
          state, hb, cb):  # fmt: skip
    """Forget the last search (only the cells it touched, not the whole grid), fill `hp` for
    this goal and omega, and open `start` (cb > 0: in the one-word heap, see `run`)."""
    for i in range(ntouched):
        g[touched[i]] = np.inf
        cell_state[touched[i]] = UNSEEN
    for k, cell in enumerate((goal, start)):
        a = cell // s0
        b = (cell - a * s0) // s1
        hp[4 * k], hp[4 * k + 1], hp[4 * k + 2] = a, b, cell - a * s0 - b * s1
    hp[4], hp[5], hp[6] = hp[0] - hp[4], hp[1] - hp[5], hp[2] - hp[6]  # start -> goal
    hp[3], hp[7] = omega, np.sqrt(hp[4] ** 2 + hp[5] ** 2 + hp[6] ** 2)
    g[start], parent[start], touched[0], cell_state[start] = 0.0, -1, start, OPEN
    fbox = np.empty(1, dtype=np.float64)
    fbox[0] = w2 * heuristic(start, s0, s1, hk, hp)
    if cb > 0:
        hv = np.int64(fbox[0])
        h[0] = (hv << (hb + cb)) | (hv << cb) | (((np.int64(1) << cb) - 1) - start)
    else:
        h[0], h[1] = fbox.view(np.int64)[0], start  # the tie key of g = 0 is the cell itself
    state[0], state[1], state[2], state[3] = 1, 0, 1, 1
