"""Parent pointers to a path: the cells from the start to the goal, jumps filled in."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def trace(parent, goal, s0, s1, pad):
    """Cells (n, 3) in unpadded (a, b, c) from the start to `goal`, jumps filled in."""
    n = 1
    x = goal
    while parent[x] >= 0:
        n += _steps(x, parent[x], s0, s1)
        x = parent[x]
    out = np.empty(n, dtype=np.int64)
    i = n - 1
    x = goal
    out[i] = x
    while parent[x] >= 0:
        p = np.int64(parent[x])
        k = _steps(x, p, s0, s1)
        step = (x - p) // k
        for j in range(1, k + 1):
            out[i - j] = x - j * step
        i -= k
        x = p
    cells = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        a = out[i] // s0
        b = (out[i] - a * s0) // s1
        cells[i, 0], cells[i, 1], cells[i, 2] = a - pad, b - pad, out[i] - a * s0 - b * s1 - pad
    return cells


@njit(cache=True)
def _steps(x, y, s0, s1):
    ax, ay = x // s0, y // s0
    bx, by = (x - ax * s0) // s1, (y - ay * s0) // s1
    cx, cy = x - ax * s0 - bx * s1, y - ay * s0 - by * s1
    return max(abs(ax - ay), abs(bx - by), abs(cx - cy))
