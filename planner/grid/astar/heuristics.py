"""Heuristics of the engine: h(n) + omega * (1 - cos(theta)), in grid cells.

h is zero, Euclidean, Manhattan, Chebyshev (unit-cost diagonals) or octile (the 3D octile formula
(sqrt3 - sqrt2) lo + (sqrt2 - 1) mid + hi over the sorted axis distances, which is the 2D one when
a grid has one layer). theta is the angle between the start->goal vector and the node->goal
vector (the term is 0 on the start-goal line and at the goal, 2 omega straight behind it).
`hp` = (goal a, b, c, omega, start->goal vector (3), its length).
"""

from __future__ import annotations

import numpy as np
from numba import njit

H_ZERO, H_EUCLID, H_MANHATTAN, H_OCTILE, H_CHEBYSHEV = 0, 1, 2, 3, 4

R2 = np.sqrt(2.0) - 1.0
R3 = np.sqrt(3.0) - np.sqrt(2.0)


@njit(cache=True)
def heuristic(node, s0, s1, kind, hp):
    """h(node) plus the angle-cosine term, for a flat cell."""
    a = node // s0
    r = node - a * s0
    b = r // s1
    return heuristic_abc(a, b, r - b * s1, kind, hp)


@njit(cache=True)
def heuristic_abc(a, b, c, kind, hp):
    """h plus the angle-cosine term at cell (a, b, c); hp = (ga, gb, gc, omega, vs, |vs|)."""
    va = hp[0] - a
    vb = hp[1] - b
    vc = hp[2] - c
    da, db, dc = abs(va), abs(vb), abs(vc)
    if kind == H_EUCLID:
        h = np.sqrt(da * da + db * db + dc * dc)
    elif kind == H_MANHATTAN:
        h = da + db + dc
    elif kind == H_OCTILE:
        h = octile(da, db, dc)
    elif kind == H_CHEBYSHEV:
        h = max(da, db, dc)
    else:
        h = 0.0
    if hp[3] != 0.0:
        vn = np.sqrt(va * va + vb * vb + vc * vc)
        if vn > 0.0 and hp[7] > 0.0:
            cos = (va * hp[4] + vb * hp[5] + vc * hp[6]) / (vn * hp[7])
            h += hp[3] * (1.0 - cos)
    return h


@njit(cache=True, inline="always")
def heuristic_2d(b, c, kind, hp):
    """heuristic_abc for a cell of a 2D grid (a = 0), without the third axis' work."""
    vb = hp[1] - b
    vc = hp[2] - c
    db, dc = abs(vb), abs(vc)
    if kind == H_OCTILE:
        h = R2 * min(db, dc) + max(db, dc)
    elif kind == H_MANHATTAN:
        h = db + dc
    elif kind == H_EUCLID:
        h = np.sqrt(db * db + dc * dc)
    elif kind == H_CHEBYSHEV:
        h = max(db, dc)
    else:
        h = 0.0
    if hp[3] != 0.0:
        vn = np.sqrt(vb * vb + vc * vc)
        if vn > 0.0 and hp[7] > 0.0:
            h += hp[3] * (1.0 - (vb * hp[5] + vc * hp[6]) / (vn * hp[7]))
    return h


@njit(cache=True)
def octile(da, db, dc):
    """Octile distance; also the length of a straight or diagonal segment with these extents."""
    lo = min(da, db, dc)
    hi = max(da, db, dc)
    return R3 * lo + R2 * (da + db + dc - lo - hi) + hi
