"""The compiled side of `lattice_astar`: the whole lattice search in one numba call, checks
included, for checkers made of sphere models (`SphereChecker`, or `AllOf` several).

Why: profiled on the MBM box problems, the Python search spent 85-88% of its time outside the
checks (heap tuples, dict lookups, ~10 us of call overhead per checker call, per pop). Here the
OPEN lists are binary heaps over arrays, the closed sets and the node-validity cache are
open-addressing hash tables, and configurations go straight to the sphere kernels
(`collision.sphere_models`) of every model in turn.

It is the same search as `lattice_astar._Side` / `LatticeAStar._search`, step for step: the
same entries in the same order (OPEN is ordered by (f, h, key, parent), a total order, so any
correct heap pops what `heapq` pops), the same checks and the same `configs_checked` (a node
counts 1, an edge the samples its resolution implies, as `CountingChecker` counts them).
`tests/planner/arm/test_lattice_core.py` holds the two to that on MBM problems. Only the time
budget is looked at less often (every 32 expansions).
"""

from __future__ import annotations

import time

import numba as nb
import numpy as np

from picksim.planner.collision.sphere_models import (
    edge_interior_ok,
    edge_samples,
    models,
    valid_all,
)

SOLVED, NO_PATH, BUDGET = 0, 1, 2
"""Status codes of `search`."""

_GOLDEN = np.uint64(11400714819323198485)  # 2^64 / golden ratio: Fibonacci hashing


@nb.njit(cache=True)
def neighbours(k, moves, klo, khi, stride, offset, root, step, target, costs, g):
    """For the in-bounds moves from lattice point k: move index, key, configuration, g and h
    (distance to the nearest target row)."""
    m, dof = moves.shape
    idx = np.empty(m, np.int64)
    keys = np.empty(m, np.int64)
    qs = np.empty((m, dof))
    n = 0
    for i in range(m):
        key = offset
        inside = True
        for d in range(dof):
            kd = k[d] + moves[i, d]
            if kd < klo[d] or kd > khi[d]:
                inside = False
                break
            key += (kd - klo[d]) * stride[d]
            qs[n, d] = root[d] + step * kd
        if inside:
            idx[n], keys[n] = i, key
            n += 1
    h = np.full(n, np.inf)
    for j in range(n):
        for t in range(len(target)):
            s = 0.0
            for d in range(dof):
                s += (qs[j, d] - target[t, d]) ** 2
            h[j] = min(h[j], np.sqrt(s))
    return idx[:n], keys[:n], qs[:n], g + costs[idx[:n]], h


@nb.njit(cache=True)
def nearest(qs, n, q, radius, limit, count):
    """The (at most `count`) rows of qs[:n] nearest to q, nearest first, that are within
    `radius` and closer than `limit`: their indices and distances."""
    d = np.empty(n)
    for i in range(n):
        s = 0.0
        for k in range(q.shape[0]):
            s += (qs[i, k] - q[k]) ** 2
        d[i] = np.sqrt(s)
    keep = np.flatnonzero((d <= radius) & (d < limit))
    order = keep[np.argsort(d[keep], kind="mergesort")][:count]
    return order, d[order]


# --- hash tables: int64 keys >= 0 (-1 = empty slot), float64 values, linear probing ---------


@nb.njit(cache=True)
def _slot(tk, key):
    mask = len(tk) - 1
    i = np.int64(((np.uint64(key) * _GOLDEN) >> np.uint64(32)) & np.uint64(mask))
    while tk[i] != key and tk[i] != -1:
        i = (i + 1) & mask
    return i


@nb.njit(cache=True)
def _get(tk, tv, key, default):
    i = _slot(tk, key)
    return tv[i] if tk[i] == key else default


@nb.njit(cache=True)
def _put(tk, tv, n, key, value):
    """Set key -> value; returns the (possibly regrown) table and its entry count."""
    i = _slot(tk, key)
    if tk[i] != key:
        tk[i] = key
        n += 1
    tv[i] = value
    if 2 * n <= len(tk):
        return tk, tv, n
    nk, nv = np.full(2 * len(tk), -1, np.int64), np.empty(2 * len(tk))
    for j in range(len(tk)):
        if tk[j] != -1:
            s = _slot(nk, tk[j])
            nk[s], nv[s] = tk[j], tv[j]
    return nk, nv, n


def new_table(capacity: int = 1024) -> tuple[np.ndarray, np.ndarray, int]:
    """An empty table (keys, values, count) for `search`'s node-validity cache."""
    return np.full(capacity, -1, np.int64), np.empty(capacity), 0


# --- OPEN: one binary heap per side over (f, h, g) floats and (key, parent, move) ints -------


@nb.njit(cache=True)
def _less(hf, hi, s, a, b):
    if hf[s, a, 0] != hf[s, b, 0]:
        return hf[s, a, 0] < hf[s, b, 0]
    if hf[s, a, 1] != hf[s, b, 1]:
        return hf[s, a, 1] < hf[s, b, 1]
    if hi[s, a, 0] != hi[s, b, 0]:
        return hi[s, a, 0] < hi[s, b, 0]
    return hi[s, a, 1] < hi[s, b, 1]


@nb.njit(cache=True)
def _swap(hf, hi, s, a, b):
    for c in range(3):
        hf[s, a, c], hf[s, b, c] = hf[s, b, c], hf[s, a, c]
        hi[s, a, c], hi[s, b, c] = hi[s, b, c], hi[s, a, c]


@nb.njit(cache=True)
def _push(hf, hi, hn, s, f, h, g, key, parent, move):
    n = hn[s]
    if n == hf.shape[1]:
        nf, ni = np.empty((2, 2 * n, 3)), np.empty((2, 2 * n, 3), np.int64)
        nf[:, :n], ni[:, :n] = hf, hi
        hf, hi = nf, ni
    hf[s, n, 0], hf[s, n, 1], hf[s, n, 2] = f, h, g
    hi[s, n, 0], hi[s, n, 1], hi[s, n, 2] = key, parent, move
    hn[s] = n + 1
    while n > 0:
        up = (n - 1) // 2
        if not _less(hf, hi, s, n, up):
            break
        _swap(hf, hi, s, n, up)
        n = up
    return hf, hi


@nb.njit(cache=True)
def _pop(hf, hi, hn, s):
    """Remove the smallest entry of side s; it is left at index hn[s] (one past the end)."""
    n = hn[s] - 1
    _swap(hf, hi, s, 0, n)
    hn[s] = n
    i = 0
    while True:
        a, b, m = 2 * i + 1, 2 * i + 2, i
        if a < n and _less(hf, hi, s, a, m):
            m = a
        if b < n and _less(hf, hi, s, b, m):
            m = b
        if m == i:
            return n
        _swap(hf, hi, s, i, m)
        i = m


# --- the search ----------------------------------------------------------------------------


@nb.njit(cache=True)
def _close(sf, si, sn, s, key, u, g, move, roots, step, moves):
    """Close a node on side s (parent u, by `move`); returns its id and the (regrown) arrays.
    Per node: sf = (g, q...), si = (key, root, parent, k...)."""
    dof = roots.shape[1]
    v = sn[s]
    if v == sf.shape[1]:
        nf, ni = np.empty((2, 2 * v, sf.shape[2])), np.empty((2, 2 * v, si.shape[2]), np.int64)
        nf[:, :v], ni[:, :v] = sf, si
        sf, si = nf, ni
    if u < 0:
        r = -1 - move
        for d in range(dof):
            si[s, v, 3 + d] = 0
    else:
        r = si[s, u, 1]
        for d in range(dof):
            si[s, v, 3 + d] = si[s, u, 3 + d] + moves[move, d]
    sf[s, v, 0] = g
    for d in range(dof):
        sf[s, v, 1 + d] = roots[r, d] + step * si[s, v, 3 + d]
    si[s, v, 0], si[s, v, 1], si[s, v, 2] = key, r, u
    sn[s] = v + 1
    return v, sf, si


@nb.njit(cache=True)
def _join(sf, si, a, z):
    """Forward chain root -> a, then backward chain z -> its root."""
    dof = sf.shape[2] - 1
    na, v = 0, a
    while v >= 0:
        na, v = na + 1, si[0, v, 2]
    nz, v = 0, z
    while v >= 0:
        nz, v = nz + 1, si[1, v, 2]
    out = np.empty((na + nz, dof))
    v, i = a, na - 1
    while v >= 0:
        out[i] = sf[0, v, 1:]
        v, i = si[0, v, 2], i - 1
    v, i = z, na
    while v >= 0:
        out[i] = sf[1, v, 1:]
        v, i = si[1, v, 2], i + 1
    return out


@nb.njit(cache=True)
def search(roots, step, klo, khi, strides, total, moves, costs, weight, radius, shots, lazy,
           bidirectional, resolution, floats, ints, foffs, ioffs, max_expansions, deadline,
           nk, nv, nn):  # fmt: skip
    """One lattice search (see the module docstring and `lattice_astar`). Start = roots[0],
    goals = roots[1:]. Returns (status, path, expansions, configurations checked) and the
    node-validity table (nk, nv, nn), which a second search may reuse."""
    dof = roots.shape[1]
    robots, scratch = models(floats, ints, foffs, ioffs)
    q = np.empty((1, dof))
    qv = np.empty(dof)
    targets = (roots[1:], roots[:1])
    sides = 2 if bidirectional else 1
    sf, si = np.empty((2, 64, 1 + dof)), np.empty((2, 64, 3 + dof), np.int64)
    sn = np.zeros(2, np.int64)
    hf, hi = np.empty((2, 256, 3)), np.empty((2, 256, 3), np.int64)
    hn = np.zeros(2, np.int64)
    ik, iv, inn = np.full(1024, -1, np.int64), np.empty(1024), 0  # closed: key * 2 + side -> id
    bk, bv, bn = np.full(16, -1, np.int64), np.empty(16), 0  # eager: key * 2 + side -> best g
    lu, lz, nl = np.empty(16, np.int64), np.empty(16, np.int64), 0  # unidirectional links
    checked, expanded = 0, 0
    empty = np.empty((0, dof))
    for r in range(len(roots)):
        key = r * total
        for d in range(dof):
            key += -klo[r, d] * strides[r, d]
        s = 0 if r == 0 else 1
        if s == 0 or bidirectional:
            hf, hi = _push(hf, hi, hn, s, 0.0, 0.0, 0.0, key, -1, -1 - r)
        else:
            v, sf, si = _close(sf, si, sn, 1, key, -1, 0.0, -1 - r, roots, step, moves)
            ik, iv, inn = _put(ik, iv, inn, key * 2 + 1, v)
    best = np.inf
    turn = 0
    while True:
        if expanded >= max_expansions:
            return BUDGET, empty, expanded, checked, nk, nv, nn
        if turn % 32 == 0 and deadline < np.inf:
            with nb.objmode(now="float64"):
                now = time.perf_counter()
            if now >= deadline:
                return BUDGET, empty, expanded, checked, nk, nv, nn
        s = turn % sides
        o = 1 - s
        turn += 1
        u = np.int64(-(2**62))  # none yet
        while hn[s] > 0:
            e = _pop(hf, hi, hn, s)
            gv, key, pu, move = hf[s, e, 2], hi[s, e, 0], hi[s, e, 1], hi[s, e, 2]
            if key < 0:
                u = key
                break
            if _get(ik, iv, key * 2 + s, -1.0) >= 0.0:
                continue
            if lazy and pu >= 0:
                known = _get(nk, nv, key, -1.0)  # -1 unknown, 0 in collision, 1 free
                if known == 0.0:
                    continue
                r = si[s, pu, 1]
                for d in range(dof):
                    qv[d] = roots[r, d] + step * (si[s, pu, 3 + d] + moves[move, d])
                if known < 0.0:
                    checked += 1
                    q[0, :] = qv
                    ok = valid_all(q, robots, scratch)
                    nk, nv, nn = _put(nk, nv, nn, key, 1.0 if ok else 0.0)
                    if not ok:
                        continue
                checked += edge_samples(sf[s, pu, 1:], qv, resolution)
                if not edge_interior_ok(sf[s, pu, 1:], qv, resolution, robots, scratch, q):
                    continue
            u, sf, si = _close(sf, si, sn, s, key, pu, gv, move, roots, step, moves)
            ik, iv, inn = _put(ik, iv, inn, key * 2 + s, u)
            # push u's in-bounds, unclosed neighbours not known to be in collision
            r = si[s, u, 1]
            idx, keys, qs, g, h = neighbours(
                si[s, u, 3:], moves, klo[r], khi[r], strides[r], r * total, roots[r], step,
                targets[s], costs, sf[s, u, 0],
            )  # fmt: skip
            for j in range(len(keys)):
                kj = keys[j]
                if _get(ik, iv, kj * 2 + s, -1.0) >= 0.0 or _get(nk, nv, kj, 1.0) == 0.0:
                    continue
                if not lazy:  # eager: only improving, valid neighbours over valid edges
                    if not g[j] < _get(bk, bv, kj * 2 + s, np.inf):
                        continue
                    if _get(nk, nv, kj, -1.0) < 0.0:
                        checked += 1
                        q[0, :] = qs[j]
                        free = 1.0 if valid_all(q, robots, scratch) else 0.0
                        nk, nv, nn = _put(nk, nv, nn, kj, free)
                        if free == 0.0:
                            continue
                    checked += edge_samples(sf[s, u, 1:], qs[j], resolution)
                    if not edge_interior_ok(sf[s, u, 1:], qs[j], resolution, robots, scratch, q):
                        continue
                    bk, bv, bn = _put(bk, bv, bn, kj * 2 + s, g[j])
                hf, hi = _push(hf, hi, hn, s, g[j] + weight * h[j], h[j], g[j], kj, u, idx[j])
            break
        if u == -(2**62):
            return NO_PATH, empty, expanded, checked, nk, nv, nn
        if u < 0:
            link = -1 - u
            return SOLVED, _join(sf, si, lu[link], lz[link]), expanded, checked, nk, nv, nn
        expanded += 1
        qu = sf[s, u, 1:]
        near, dist = nearest(sf[o, :, 1:], sn[o], qu, radius, best - sf[s, u, 0], shots)
        good = np.zeros(len(near), np.bool_)
        for j in range(len(near)):
            checked += edge_samples(qu, sf[o, near[j], 1:], resolution)
            good[j] = edge_interior_ok(qu, sf[o, near[j], 1:], resolution, robots, scratch, q)
        for j in range(len(near)):
            if not good[j]:
                continue
            if bidirectional:
                a, z = (u, near[j]) if s == 0 else (near[j], u)
                return SOLVED, _join(sf, si, a, z), expanded, checked, nk, nv, nn
            best = min(best, sf[0, u, 0] + dist[j])
            if nl == len(lu):
                lu, lz = np.concatenate((lu, lu)), np.concatenate((lz, lz))
            lu[nl], lz[nl] = u, near[j]
            hf, hi = _push(hf, hi, hn, 0, sf[0, u, 0] + dist[j], 0.0, 0.0, -1 - nl, -1, 0)
            nl += 1
