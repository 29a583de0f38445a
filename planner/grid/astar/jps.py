"""Jump Point Search successors for 8-connected 2D grids without corner cutting.

Symmetry pruning in the sense of Harabor & Grastien (2011; the no-corner-cutting rules of their
2014 paper): a node's successors are the next jump points in its natural directions, plus forced
ones. Works on the padded, flattened grid of the engine (2D slab: offsets +-1 along c, +-s1 along
b). Rules, with d the direction from the parent:
- diagonal d = (dv, dh): jump along dh, along dv and along d; no forced neighbours (a legal
  diagonal needs both side cells free, so every other neighbour is reached as cheaply without x);
- straight d: jump along d; for each side p, if x+p is free but x-d+p is blocked (p was reachable
  only through x), jump along p and along d+p as well;
- a straight scan stops at the goal or at a cell with such a forced side; a diagonal scan stops
  at the goal or where one of its two straight scans finds a jump point.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def _straight(free, x, d, p, goal):
    """Next jump point from x along d (p: either perpendicular offset), or -1."""
    n = x
    a = free[x + p]  # the side cells of the previous cell on the ray
    b = free[x - p]
    while True:
        n += d
        if free[n] == 0:
            return -1
        if n == goal:
            return n
        a1 = free[n + p]
        b1 = free[n - p]
        if (a1 > a) | (b1 > b):  # a side free here but blocked one step back: forced
            return n
        a = a1
        b = b1


@njit(cache=True)
def _diagonal(free, x, dv, dh, goal):
    """Next jump point from x along dv + dh, or -1."""
    n = x
    while True:
        if free[n + dh] == 0 or free[n + dv] == 0 or free[n + dv + dh] == 0:
            return -1
        n += dv + dh
        if n == goal:
            return n
        if _straight(free, n, dh, dv, goal) >= 0 or _straight(free, n, dv, dh, goal) >= 0:
            return n


@njit(cache=True)
def _add(out, k, j):
    if j >= 0:
        out[k] = j
        return k + 1
    return k


@njit(cache=True)
def successors(free, x, parent, s1, goal, out):
    """Write x's jump-point successors into `out` (length >= 8); return how many."""
    k = 0
    if parent < 0:
        for d, p in ((1, s1), (-1, s1), (s1, 1), (-s1, 1)):
            k = _add(out, k, _straight(free, x, d, p, goal))
        for dv in (-s1, s1):
            for dh in (-1, 1):
                k = _add(out, k, _diagonal(free, x, dv, dh, goal))
        return k
    db = np.sign(x // s1 - parent // s1)
    dc = np.sign(x % s1 - parent % s1)
    dv = db * s1
    dh = dc
    if db != 0 and dc != 0:
        k = _add(out, k, _straight(free, x, dh, s1, goal))
        k = _add(out, k, _straight(free, x, dv, 1, goal))
        k = _add(out, k, _diagonal(free, x, dv, dh, goal))
    elif dc != 0:
        k = _add(out, k, _straight(free, x, dh, s1, goal))
        for p in (s1, -s1):
            if free[x + p] and not free[x - dh + p]:
                k = _add(out, k, _straight(free, x, p, 1, goal))
                k = _add(out, k, _diagonal(free, x, p, dh, goal))
    else:
        k = _add(out, k, _straight(free, x, dv, 1, goal))
        for p in (1, -1):
            if free[x + p] and not free[x - dv + p]:
                k = _add(out, k, _straight(free, x, p, s1, goal))
                k = _add(out, k, _diagonal(free, x, dv, p, goal))
    return k
