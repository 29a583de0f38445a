"""The order in which to visit fruit: an open tour from the robot's start over a cost matrix.

`cost[i, j]` is what visiting j right after i costs (seconds of driving and arm overhead,
estimated by the pick planner); `start[j]` the same from where the robot stands. The tour's
cost is start[o0] + cost[o0, o1] + ... ; what every visit costs anyway (the pick itself) is
left out, since no order changes it.

- nearest: nearest-first, the cheapest next visit each time (the classic baseline);
- two-opt: nearest-first, then 2-opt (segment reversals) and or-opt (moves of 1-3 stops)
  until no move improves;
- de: the paper's differential evolution over random keys (a key per fruit; the order sorts
  them), its population seeded with the two-opt tour;
- exact: Held-Karp dynamic programming, the optimal tour (up to EXACT_MAX stops, else
  two-opt).

Every method is deterministic: DE draws from the seed it is given, and its budget counts
generations, never seconds.
"""

from __future__ import annotations

from collections.abc import Callable

import numba as nb
import numpy as np
from scipy.optimize import differential_evolution

EXACT_MAX = 16
"""Held-Karp's tables are 2^n x n: 16 stops is 1 048 576 entries each (16 MB, ~0.1 s)."""
DE_GENERATIONS = 200
DE_POPULATION = 8
"""DE's population is DE_POPULATION x the number of stops (scipy's `popsize`)."""


UNREACHABLE_S = 1e6
"""What a visit no drive reaches costs (an infinite entry of the cost matrix): more than any
tour of real drives, so that an order avoids it where it can (and Held-Karp's table stays
finite: an infinite optimum had no tour to read back)."""


def finite(start: np.ndarray, cost: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """start and cost as float arrays with every non-finite entry UNREACHABLE_S."""
    start = np.where(np.isfinite(start), start, UNREACHABLE_S).astype(float)
    cost = np.where(np.isfinite(cost), cost, UNREACHABLE_S).astype(float)
    return start, cost


def tour_cost(order: np.ndarray, start: np.ndarray, cost: np.ndarray) -> float:
    """start[o0] + sum of cost[o_k, o_k+1]; 0 for an empty order."""
    order = np.asarray(order, dtype=np.int64)
    if len(order) == 0:
        return 0.0
    return float(start[order[0]] + cost[order[:-1], order[1:]].sum())


def nearest_first(start: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """The cheapest next stop each time (ties: the lower index)."""
    n = len(start)
    left = np.ones(n, dtype=bool)
    order = []
    row = np.asarray(start, dtype=float)
    for _ in range(n):
        k = int(np.argmin(np.where(left, row, np.inf)))
        order.append(k)
        left[k] = False
        row = cost[k]
    return np.array(order, dtype=np.int64)


@nb.njit(cache=True)
def _improve(order, start, cost):
    """2-opt and or-opt moves on an open tour until none improves it (first improvement)."""
    n = len(order)
    tour = order.copy()
    better = True
    while better:
        better = False
        for i in range(n - 1):  # reverse tour[i..j]
            before = start[tour[i]] if i == 0 else cost[tour[i - 1], tour[i]]
            for j in range(i + 1, n):
                old = before + (cost[tour[j], tour[j + 1]] if j + 1 < n else 0.0)
                new = (start[tour[j]] if i == 0 else cost[tour[i - 1], tour[j]]) + (
                    cost[tour[i], tour[j + 1]] if j + 1 < n else 0.0
                )
                inner_old, inner_new = 0.0, 0.0
                for k in range(i, j):  # reversal changes the direction of asymmetric costs
                    inner_old += cost[tour[k], tour[k + 1]]
                    inner_new += cost[tour[k + 1], tour[k]]
                if new + inner_new < old + inner_old - 1e-9:
                    tour[i : j + 1] = tour[i : j + 1][::-1].copy()
                    better = True
                    break
            if better:
                break
        if better:
            continue
        for length in range(1, 4):  # move tour[i..i+length-1] elsewhere
            for i in range(n - length + 1):
                seg = tour[i : i + length].copy()
                rest = np.concatenate((tour[:i], tour[i + length :]))
                base = _cost(tour, start, cost)
                for at in range(len(rest) + 1):
                    if at == i:
                        continue
                    cand = np.concatenate((rest[:at], seg, rest[at:]))
                    if _cost(cand, start, cost) < base - 1e-9:
                        tour = cand
                        better = True
                        break
                if better:
                    break
            if better:
                break
    return tour


@nb.njit(cache=True)
def _cost(order, start, cost):
    total = start[order[0]]
    for k in range(len(order) - 1):
        total += cost[order[k], order[k + 1]]
    return total


def two_opt(start: np.ndarray, cost: np.ndarray, order: np.ndarray | None = None) -> np.ndarray:
    """`order` (default nearest-first) improved by 2-opt and or-opt to a local optimum."""
    order = nearest_first(start, cost) if order is None else np.asarray(order, dtype=np.int64)
    if len(order) < 2:
        return order
    return _improve(order, np.asarray(start, float), np.asarray(cost, float))


@nb.njit(cache=True)
def _held_karp(start, cost):
    n = len(start)
    full = 1 << n
    best = np.full((full, n), np.inf)
    back = np.full((full, n), -1, np.int64)
    for j in range(n):
        best[1 << j, j] = start[j]
    for mask in range(1, full):
        for j in range(n):
            v = best[mask, j]
            if not (mask >> j) & 1 or v == np.inf:
                continue
            for k in range(n):
                if (mask >> k) & 1:
                    continue
                m2 = mask | (1 << k)
                c = v + cost[j, k]
                if c < best[m2, k]:
                    best[m2, k] = c
                    back[m2, k] = j
    j = int(np.argmin(best[full - 1]))
    order = np.empty(n, np.int64)
    mask = full - 1
    for pos in range(n - 1, -1, -1):
        order[pos] = j
        prev = back[mask, j]
        mask ^= 1 << j
        j = prev
    return order


def exact(start: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """The optimal open tour (Held-Karp) for up to EXACT_MAX stops; two-opt beyond."""
    if len(start) > EXACT_MAX:
        return two_opt(start, cost)
    if len(start) == 0:
        return np.zeros(0, dtype=np.int64)
    return _held_karp(*finite(np.asarray(start, float), np.asarray(cost, float)))


def de_order(start: np.ndarray, cost: np.ndarray, seed: int = 0,
             generations: int = DE_GENERATIONS) -> np.ndarray:  # fmt: skip
    """Random-key DE (scipy's `differential_evolution`, best1bin, `generations` iterations,
    no polishing): a vector in [0, 1)^n is the order that sorts it. The initial population
    holds the two-opt tour, so the result is never worse than two-opt's."""
    n = len(start)
    seeded = two_opt(start, cost)
    if n < 3:
        return seeded
    start, cost = np.asarray(start, float), np.asarray(cost, float)
    size = DE_POPULATION * n
    rng = np.random.default_rng(seed)
    init = rng.random((size, n))
    init[0] = np.argsort(seeded) / n  # keys whose sort is the two-opt tour

    def f(keys: np.ndarray) -> np.ndarray:  # vectorized: keys (n, S) -> (S,)
        orders = np.argsort(keys, axis=0, kind="stable").T
        return start[orders[:, 0]] + cost[orders[:, :-1], orders[:, 1:]].sum(axis=1)

    res = differential_evolution(
        f, [(0.0, 1.0)] * n, maxiter=generations, popsize=DE_POPULATION, init=init,
        rng=rng, polish=False, tol=0.0, vectorized=True, updating="deferred",
    )  # fmt: skip
    found = np.argsort(res.x, kind="stable").astype(np.int64)
    return found if _cost(found, start, cost) < _cost(seeded, start, cost) else seeded


ORDERS: dict[str, Callable[..., np.ndarray]] = {
    "nearest": lambda start, cost, seed=0: nearest_first(*finite(start, cost)),
    "two-opt": lambda start, cost, seed=0: two_opt(*finite(start, cost)),
    "de": lambda start, cost, seed=0: de_order(*finite(start, cost), seed),
    "exact": lambda start, cost, seed=0: exact(*finite(start, cost)),
}
"""Each (start, cost, seed) -> order; infinite costs count as UNREACHABLE_S."""
