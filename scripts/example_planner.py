"""An example arm planner, packaged as a plugin: a straight joint-space line where it is valid,
else a seeded bidirectional RRT whose trees try to join through batched edge checks, then a
greedy shortcut. It keeps the protocol that `picksim.planner.registry`'s docstring sets out:

- it never raises for a bad query: `query_options` names what is wrong -> BAD_INPUT;
- every edge is checked with the checker's batched `edges_valid` at `problem.resolution`, and the
  path is re-checked there before it is returned: what `plan` returns passes the episode's check;
- work is counted, not timed: one RRT iteration is one expansion, bounded by
  `Budget.max_expansions` (and `max_iterations`); `max_seconds` only a safety net. Checks are
  counted by CountingChecker. The only randomness is `problem.rng()`: same seed, same path;
- a sampler cannot prove that no path exists, so it never says NO_PATH: out of iterations it
  says BUDGET_EXHAUSTED (a complete search, such as the lattice A*, may say NO_PATH).

Package it (this file as `example_planner.py` beside a pyproject.toml), then `pip install .`:

    [project]
    name = "picksim-example-planner"
    version = "0.1"
    dependencies = ["picksim"]

    [tool.setuptools]
    py-modules = ["example_planner"]

    [project.entry-points."picksim.planners"]
    example-rrt = "example_planner:make_planner"

`picksim planners` then lists `example-rrt`, and `picksim run|eval|mbm-bench --planner example-rrt`
uses it (evaluation workers too: they read the same installed metadata).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import (
    CountingChecker,
    PlanProblem,
    PlanResult,
    PlanStats,
    Status,
    query_options,
)


@dataclass(frozen=True)
class ExampleOptions:
    """`step`: the longest RRT extension (L2, rad); `connect_k`: nodes of the other tree each new
    node tries to join in one batched call, those within `connect_range` (L2, rad)."""

    step: float = 0.5
    connect_k: int = 8
    connect_range: float = 2.0
    max_iterations: int = 20000


class _Tree:
    """Nodes and parents in growable arrays; roots have parent -1."""

    def __init__(self, roots: np.ndarray) -> None:
        self._q = np.array(roots, dtype=np.float64)
        self.parent = [-1] * len(roots)

    @property
    def q(self) -> np.ndarray:
        return self._q[: len(self.parent)]

    def add(self, q: np.ndarray, parent: int) -> int:
        if len(self.parent) == len(self._q):  # double the storage: amortised O(1) per node
            self._q = np.vstack([self._q, np.empty_like(self._q)])
        self._q[len(self.parent)] = q
        self.parent.append(parent)
        return len(self.parent) - 1

    def nearest(self, q: np.ndarray, k: int, within: float = math.inf) -> np.ndarray:
        d = np.linalg.norm(self.q - q, axis=1)
        order = np.argsort(d, kind="stable")[:k]
        return order[d[order] <= within]

    def to_root(self, i: int) -> np.ndarray:
        out = []
        while i >= 0:
            out.append(self._q[i])
            i = self.parent[i]
        return np.array(out)


class ExamplePlanner:
    """Straight line if valid, else a seeded bidirectional RRT + greedy shortcut (an example)."""

    name = "example-rrt"

    def __init__(self, options: ExampleOptions | None = None) -> None:
        self.options = options or ExampleOptions()

    def plan(self, problem: PlanProblem) -> PlanResult:
        t0, dof = time.perf_counter(), problem.checker.dof
        opts, reason = query_options(problem, self.options)
        if reason:
            return PlanResult.failed(Status.BAD_INPUT, reason, dof, planner=self.name)
        checker, res = CountingChecker(problem.checker), problem.resolution
        lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
        goals = problem.goals[((problem.goals >= lo) & (problem.goals <= hi)).all(axis=1)]
        goals = goals[checker.valid(goals)]
        starts = np.repeat(problem.start[None], len(goals), axis=0)
        direct = np.flatnonzero(checker.edges_valid(starts, goals, res))
        if len(direct):  # checked at `res` already: this is the answer
            stats = PlanStats(0, checker.count, {"search": time.perf_counter() - t0})
            line = np.vstack([problem.start, goals[direct[0]]])
            stats.lengths["search"] = path_length(line)
            return PlanResult(Status.SOLVED, line, "", stats, self.name)
        path, iterations, why = grow_trees(problem, opts, checker, goals, t0)
        stats = PlanStats(iterations, 0, {"search": time.perf_counter() - t0})
        if path is None:
            stats.configs_checked = checker.count
            why = f"no connection after {iterations} iterations{why}"
            return PlanResult.failed(
                Status.BUDGET_EXHAUSTED, why, dof, stats=stats, planner=self.name
            )
        stats.lengths["search"] = path_length(path)
        t1 = time.perf_counter()
        path = shortcut(path, checker, res)
        ok = path_valid(checker, path, res)  # the episode's re-check, here first
        stats.seconds["shortcut"] = time.perf_counter() - t1
        stats.lengths["shortcut"] = path_length(path)
        stats.configs_checked = checker.count
        if not ok:
            why = "the path failed the re-check at the problem's resolution"
            return PlanResult.failed(
                Status.BUDGET_EXHAUSTED, why, dof, stats=stats, planner=self.name
            )
        return PlanResult(Status.SOLVED, path, "", stats, self.name)


def grow_trees(problem: PlanProblem, opts: ExampleOptions, checker: CountingChecker,
               goals: np.ndarray, t0: float) -> tuple[np.ndarray | None, int, str]:  # fmt: skip
    """Bidirectional RRT, the trees taking turns: extend one `step` toward a uniform sample (the
    edge checked at the problem's resolution), then try to join the new node to the other
    tree's nearest nodes, all in one batched call. (path or None, iterations, why stopped)."""
    res = problem.resolution
    lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    path, iterations, why = None, 0, ""
    budget = problem.budget
    cap = opts.max_iterations
    if budget.max_expansions is not None:
        cap = min(cap, budget.max_expansions)
    max_s = math.inf if budget.max_seconds is None else budget.max_seconds
    rng, trees = problem.rng(), (_Tree(problem.start[None]), _Tree(goals))
    while path is None and iterations < cap:
        if time.perf_counter() - t0 > max_s:
            why = f" (safety net: {max_s:g} s)"
            break
        grow, other = trees if iterations % 2 == 0 else trees[::-1]
        iterations += 1
        target = rng.uniform(lo, hi)
        near = int(grow.nearest(target, 1)[0])
        step = target - grow.q[near]
        new = grow.q[near] + step * min(1.0, opts.step / max(np.linalg.norm(step), 1e-12))
        if not checker.edges_valid(grow.q[near][None], new[None], res)[0]:
            continue
        v = grow.add(new, near)
        ks = other.nearest(new, opts.connect_k, opts.connect_range)
        ok = checker.edges_valid(other.q[ks], np.repeat(new[None], len(ks), axis=0), res)
        if ok.any():
            mine, theirs = grow.to_root(v)[::-1], other.to_root(int(ks[np.argmax(ok)]))
            path = np.vstack([mine, theirs] if grow is trees[0] else [theirs[::-1], mine[::-1]])
    return path, iterations, why


def shortcut(path: np.ndarray, checker: CountingChecker, res: float) -> np.ndarray:
    """Greedy: from each kept waypoint jump to the farthest later one that a valid straight edge
    reaches, all candidates judged in one batched call per kept waypoint."""
    out, i = [path[0]], 0
    while i < len(path) - 1:
        later = path[i + 1 :]
        ok = checker.edges_valid(np.repeat(path[i][None], len(later), axis=0), later, res)
        i += 1 + (int(np.flatnonzero(ok)[-1]) if ok.any() else 0)
        out.append(path[i])
    return np.array(out)


def make_planner(**options: Any) -> ExamplePlanner:
    """Straight line if valid, else a seeded bidirectional RRT + greedy shortcut (an example)."""
    return ExamplePlanner(ExampleOptions(**options))
