"""Successor rule for the table-driven loop of the engine (3D grids, 3D pruning).

`table` writes the successors of x into scratch arrays (cell, step cost, (a, b, c)) and returns
how many it wrote. A diagonal move needs every cell it crosses free (no corner cutting); see
`moves`. 2D grids have their neighbour rule written into the engine's loop instead.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True)
def put(sn, sg, sabc, k, cell, cost, a, b, c):
    """Write successor k; return k + 1."""
    sn[k] = cell
    sg[k] = cost
    sabc[k, 0], sabc[k, 1], sabc[k, 2] = a, b, c
    return k + 1


@njit(cache=True)
def table(free, x, a, b, c, deltas, offsets, costs, sides, nsides, prune, row, sn, sg,
          sabc):  # fmt: skip
    """Legal moves from the table (no cut corners), less those the pruning row drops."""
    k = 0
    for m in range(offsets.shape[0]):
        nb = x + offsets[m]
        if free[nb] == 0:
            continue
        legal = True
        for j in range(nsides[m]):
            if free[x + sides[m, j]] == 0:
                legal = False
                break
        if legal and (row == 0 or keep(free, x, prune, row, m)):
            k = put(sn, sg, sabc, k, nb, costs[m], a + deltas[m, 0], b + deltas[m, 1],
                     c + deltas[m, 2])  # fmt: skip
    return k


@njit(cache=True)
def move_index(delta, offsets):
    for m in range(offsets.shape[0]):
        if offsets[m] == delta:
            return m
    return -1


@njit(cache=True)
def keep(free, node, prune, row, m):
    """Pruning table: keep move m unless one of its listed alternatives is entirely free."""
    alts = prune[row, m]
    for i in range(alts.shape[0]):
        if alts[i, 0] == 0:
            return True
        ok = True
        for k in range(1, alts.shape[1]):
            off = alts[i, k]
            if off == 0:
                break
            if free[node + off] == 0:
                ok = False
                break
        if ok:
            return False
    return True
