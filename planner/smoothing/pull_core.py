"""The compiled side of tightening's pulls (`tighten._pull`), for checkers made of sphere
models (`SphereChecker`, or `AllOf` several): all the rounds of one level in one numba call.

Why: on the MBM box problems the Python pulls spent 2.8 of their 4.8 ms per problem outside
the checks (masks, chord targets and ~10 us of call overhead per batched check, two or three
per half round).

It is the same pulling as `tighten._pull`, move for move: the vertices of a half round are
independent (each sees only its fixed neighbours), so trying them one at a time here gives
the moves the batched calls give there; the screen's answer for an edge is the validity of
its two endpoints and of its interior samples, as `SphereChecker.edges_valid` samples them,
with each vertex's validity evaluated once and kept until the vertex moves; the count of
configurations is the one `CountingChecker` gives the batched calls (every sample asked
about, endpoints included). `tests/planner/smoothing/test_pull_core.py` holds the two to
that on MBM problems.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from picksim.planner.collision.sphere_models import (
    edge_interior_ok,
    edge_samples,
    models,
    valid_all,
)

_UNKNOWN, _FREE, _BLOCKED = 0, 1, 2


@nb.njit(cache=True)
def _vertex_ok(k, p, state, robots, scratch, q):
    if state[k] == _UNKNOWN:
        q[0, :] = p[k]
        state[k] = _FREE if valid_all(q, robots, scratch) else _BLOCKED
    return state[k] == _FREE


@nb.njit(cache=True)
def _try(a, cand, b, ka, kb, p, state, screen, robots, scratch, q):
    """Whether both edges a -> cand -> b pass the screen (cand's validity is evaluated here;
    a and b are vertices ka, kb of p, evaluated once)."""
    q[0, :] = cand
    if not valid_all(q, robots, scratch):
        return False
    if not _vertex_ok(ka, p, state, robots, scratch, q):
        return False
    if not edge_interior_ok(a, cand, screen, robots, scratch, q):
        return False
    if not _vertex_ok(kb, p, state, robots, scratch, q):
        return False
    return edge_interior_ok(cand, b, screen, robots, scratch, q)


@nb.njit(cache=True)
def _half_round(p, fresh, state, first, fractions, screen, robots, scratch, q):
    """`tighten._pull` on vertices first, first + 2, ...: returns (moved, samples asked)."""
    n, dof = p.shape
    a, b = np.empty(dof), np.empty(dof)
    steps = np.empty((2, dof))
    moved, asked = False, np.int64(0)
    for i in range(first, n - 1, 2):
        a[:] = p[i - 1]
        b[:] = p[i + 1]
        dot, norm2 = 0.0, 0.0
        for d in range(dof):
            dot += (p[i, d] - a[d]) * (b[d] - a[d])
            norm2 += (b[d] - a[d]) * (b[d] - a[d])
        t = min(max(dot / max(norm2, 1e-300), 0.0), 1.0)
        big = np.zeros(2, np.bool_)
        for d in range(dof):
            steps[0, d] = (a[d] + t * (b[d] - a[d])) - p[i, d]
            steps[1, d] = 0.5 * (a[d] + b[d]) - p[i, d]
            big[0] |= abs(steps[0, d]) > 1e-6
            big[1] |= abs(steps[1, d]) > 1e-6
        if not (fresh[i] and (big[0] or big[1])):
            continue
        fresh[i] = False
        for s in range(2):
            if not big[s]:
                continue
            won = False
            for fraction in fractions:
                cand = p[i] + fraction * steps[s]
                asked += edge_samples(a, cand, screen) + edge_samples(cand, b, screen)
                if _try(a, cand, b, i - 1, i + 1, p, state, screen, robots, scratch, q):
                    p[i] = cand
                    state[i] = _FREE
                    fresh[i - 1] = fresh[i] = fresh[i + 1] = True
                    moved = won = True
                    break
            if won:
                break
    return moved, asked


@nb.njit(cache=True)
def pull_level(p, rounds, fractions, screen, floats, ints, foffs, ioffs):
    """Up to `rounds` rounds of pulling on p (K, dof), in place (odd vertices, then even
    ones, as `tighten.pull_rounds`); stops after a round that moved nothing. Returns the path
    after each round that moved something (R, K, dof) and the configurations asked about."""
    robots, scratch = models(floats, ints, foffs, ioffs)
    n, dof = p.shape
    q = np.empty((1, dof))
    fresh = np.ones(n, np.bool_)
    state = np.zeros(n, np.int8)
    rows = np.empty((rounds, n, dof))
    kept, asked = 0, np.int64(0)
    for _ in range(rounds):
        moved, k = _half_round(p, fresh, state, 1, fractions, screen, robots, scratch, q)
        asked += k
        again, k = _half_round(p, fresh, state, 2, fractions, screen, robots, scratch, q)
        asked += k
        if not (moved or again):
            break
        rows[kept] = p
        kept += 1
    return rows[:kept], asked
