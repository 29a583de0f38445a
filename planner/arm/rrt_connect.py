"""RRT-Connect (Kuffner and LaValle 2000) on the batched sphere checker: the arm planner's
answer where the lattice stalls (a 0.4 rad lattice cannot thread a thin shelf or a bar gap).

Two trees, one from the start and one from every goal; each iteration samples a configuration
uniformly in the joint box, EXTENDs one tree one step (at most `range`, L2) toward it, as far as
the step is free (OMPL's EXTEND drops a step that is not free in full: from a start boxed in by
branches that tree hardly grows), and CONNECTs the other tree toward the new node as far as it
goes. Checks are batched:
the whole CONNECT chain (steps of `range` up to the target) goes to one `edges_valid` call and
the valid prefix is kept. Work is counted, never timed: an iteration is one expansion, the
query's `Budget.max_expansions` (less what an earlier stage spent) and `max_iterations` bound it;
the same seed gives the same path. Edges are checked at the coarse `search_resolution`; the
pipeline re-checks the path it returns at the problem's resolution.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from picksim.planner.arm.path import path_length
from picksim.planner.arm.problem import (
    CountingChecker,
    PlanProblem,
    PlanResult,
    PlanStats,
    Status,
    query_options,
)


@dataclass(frozen=True)
class RRTOptions:
    """`range`: the longest EXTEND step (L2, rad; None: 0.2 x the joint box's diagonal, OMPL's
    rule); `max_iterations`: iterations at most (the budget may stop it earlier);
    `search_resolution`: the edge check step (max-norm, rad); `substep` (L2, rad): an EXTEND
    that hits an obstacle keeps its free part, to the last free point this far apart."""

    range: float | None = None
    max_iterations: int = 20000
    search_resolution: float = 1.0 / 64.0
    substep: float = 0.25

    def __post_init__(self) -> None:
        if self.range is not None and not self.range > 0:
            raise ValueError(f"range must be > 0, got {self.range}")
        if self.max_iterations < 1 or not self.search_resolution > 0:
            raise ValueError("max_iterations must be >= 1 and search_resolution > 0")
        if not self.substep > 0:
            raise ValueError(f"substep must be > 0, got {self.substep}")


class _Tree:
    """Nodes (grown by doubling) and their parents; roots have parent -1."""

    def __init__(self, roots: np.ndarray) -> None:
        self.q = np.empty((max(64, 2 * len(roots)), roots.shape[1]))
        self.parent = np.empty(len(self.q), dtype=np.int64)
        self.n = 0
        for r in roots:
            self.add(r, -1)

    def add(self, q: np.ndarray, parent: int) -> int:
        if self.n == len(self.q):
            self.q = np.vstack([self.q, np.empty_like(self.q)])
            self.parent = np.concatenate([self.parent, np.empty_like(self.parent)])
        self.q[self.n], self.parent[self.n] = q, parent
        self.n += 1
        return self.n - 1

    def nearest(self, q: np.ndarray) -> int:
        d = self.q[: self.n] - q
        return int(np.argmin(np.einsum("ij,ij->i", d, d)))

    def chain(self, v: int) -> np.ndarray:
        """Root to v."""
        out = []
        while v >= 0:
            out.append(self.q[v])
            v = int(self.parent[v])
        return np.array(out[::-1])


class RRTConnect:
    """`Planner`: RRT-Connect from the start to any of the goals (see the module docstring)."""

    def __init__(self, options: RRTOptions | None = None, name: str = "rrt-connect"):
        self.options = options or RRTOptions()
        self.name = name

    def plan(self, problem: PlanProblem) -> PlanResult:
        t0 = time.perf_counter()
        dof = problem.checker.dof
        opts, reason = query_options(problem, self.options)
        if reason:
            return PlanResult.failed(Status.BAD_INPUT, reason, dof, planner=self.name)
        checker = CountingChecker(problem.checker)
        lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
        step = opts.range or 0.2 * float(np.linalg.norm(hi - lo))
        goals = problem.goals[np.all((problem.goals >= lo) & (problem.goals <= hi), axis=1)]
        goals = goals[checker.valid(goals)]
        b = problem.budget
        cap = opts.max_iterations
        if b.max_expansions is not None:
            cap = min(cap, int(b.max_expansions))
        max_s = math.inf if b.max_seconds is None else b.max_seconds
        rng = problem.rng()
        start_tree, goal_tree = _Tree(problem.start[None]), _Tree(goals)
        grow, other = start_tree, goal_tree
        res = opts.search_resolution
        found = None
        iterations = 0
        while iterations < cap and time.perf_counter() - t0 < max_s:
            iterations += 1
            target = rng.uniform(lo, hi)
            near = grow.nearest(target)
            q_new = _free_prefix(grow.q[near], _steer(grow.q[near], target, step), opts.substep,
                                 checker, res)  # fmt: skip
            if q_new is None:
                grow, other = other, grow
                continue
            v = grow.add(q_new, near)
            u = _connect(other, q_new, step, checker, res)
            if u is not None:
                a, z = (v, u) if grow is start_tree else (u, v)
                found = np.vstack([start_tree.chain(a), goal_tree.chain(z)[::-1]])
                break
            grow, other = other, grow
        secs = time.perf_counter() - t0
        stats = PlanStats(iterations, checker.count, {"search": secs})
        if found is not None:
            found = _drop_repeats(found)
            stats.lengths["search"] = path_length(found)
            return PlanResult(Status.SOLVED, found, "", stats, self.name)
        nodes = start_tree.n + goal_tree.n
        why = f"no connection after {iterations} iterations ({nodes} nodes)"
        return PlanResult.failed(Status.BUDGET_EXHAUSTED, why, dof, stats=stats, planner=self.name)


def _steer(a: np.ndarray, b: np.ndarray, step: float) -> np.ndarray:
    d = b - a
    n = float(np.linalg.norm(d))
    return b.copy() if n <= step else a + d * (step / n)


def _free_prefix(a, b, substep, checker, res) -> np.ndarray | None:
    """The farthest of the points `substep` apart from a to b that a free straight move from a
    reaches (all judged in one batched call), or None if not even the first."""
    n = max(1, int(math.ceil(float(np.linalg.norm(b - a)) / substep)))
    pts = a + (b - a) * (np.arange(n + 1) / n)[:, None]
    ok = checker.edges_valid(pts[:-1], pts[1:], res)
    free = n if ok.all() else int(np.argmin(ok))
    return pts[free] if free > 0 else None


def _connect(tree: _Tree, target: np.ndarray, step: float, checker, res: float) -> int | None:
    """Grow `tree` from its node nearest `target` straight toward it, in steps of at most
    `step`, as far as the edges are free (all steps judged in one batched call). Returns the
    node at `target` when it was reached, else None (the free prefix stays in the tree)."""
    near = tree.nearest(target)
    a = tree.q[near]
    n = max(1, int(math.ceil(float(np.linalg.norm(target - a)) / step)))
    pts = a + (target - a) * (np.arange(n + 1) / n)[:, None]
    pts[-1] = target
    ok = checker.edges_valid(pts[:-1], pts[1:], res)
    free = n if ok.all() else int(np.argmin(ok))
    v = near
    for k in range(1, free + 1):
        v = tree.add(pts[k], v)
    return v if free == n else None


def _drop_repeats(path: np.ndarray) -> np.ndarray:
    """The path without consecutive duplicates (the two trees meet at one configuration)."""
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.any(np.abs(np.diff(path, axis=0)) > 1e-12, axis=1)
    return path[keep]
