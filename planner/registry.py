"""Arm planners by name: one explicit dict that the CLI, the benchmark and evaluation use.

| name | what |
|---|---|
| astar | classic lattice A* (0.4 rad): axis moves, optimal (w = 1), eager checks, one way |
| improved-astar | lazy, weighted (w = 3), bidirectional lattice A*, diagonal moves, shots |
| de-astar | improved-astar (RRT-Connect where it stalls), shortcut, DE, tightening (default) |
| rrt-connect | our RRT-Connect alone, on the batched checker (de-astar's fallback stage) |
| ompl-rrtconnect | OMPL RRTConnect + simplifyMax (only when `ompl` imports: `baselines` extra) |

Measured on the public MBM scenarios (scripts/bench_mbm.py): `astar` solves 1 of the first
10 problems per scenario within 1 s; `de-astar` solves all 296 valid ones.

`make_planner(name, **options)` builds one; an option goes to every stage whose options have a
field of that name (e.g. step=0.2 to the search, generations=10 to DE); unknown ones are an error.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from typing import Any

from picksim.planner.arm.hybrid_search import HybridOptions, HybridSearch
from picksim.planner.arm.lattice_astar import CLASSIC, LatticeAStar, LatticeOptions
from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import (
    CountingChecker,
    Finisher,
    Planner,
    PlanProblem,
    PlanResult,
    Refiner,
    Status,
    unknown_options,
    with_overrides,
)
from picksim.planner.arm.rrt_connect import RRTConnect, RRTOptions
from picksim.planner.smoothing.de_refine import DEOptions, DERefiner
from picksim.planner.smoothing.shortcut import ShortcutOptions, Shortcutter
from picksim.planner.smoothing.tighten import Tightener, TightenOptions


class Pipeline:
    """A search, then refiners in order, each given the time the budget has left.

    Stages run at the search's coarse `search_resolution`, and the final path alone is then
    re-checked at the problem's (dense) resolution: one dense pass instead of one per stage.
    If it fails, the previous stage's path is tried, and so on back to the search's; if even
    that fails, the whole pipeline runs again with every stage checking at the dense
    resolution itself. So a returned path always passes the dense re-check. Stats: seconds
    and lengths per stage ("recheck" is the final dense pass), counts summed; a stage whose
    path was rejected gets the length of the path returned instead.

    A `finisher` (optional) works at the dense resolution on the last stage's path and checks
    its own result there: when it can vouch for it, that is the answer and the re-check is
    not run again; when it cannot (its input fails the dense check), the re-check and its
    fallbacks above find a path that passes, and the finisher starts again from that one."""

    def __init__(self, name: str, search: Planner, refiners: Sequence[Refiner],
                 finisher: Finisher | None = None):  # fmt: skip
        self.name, self.search, self.refiners = name, search, list(refiners)
        self.finisher = finisher

    def stage_options(self) -> list[Any]:
        stages = (self.search, *self.refiners, *([self.finisher] if self.finisher else []))
        return [s.options for s in stages]

    def plan(self, problem: PlanProblem) -> PlanResult:
        t0 = time.perf_counter()
        reason = unknown_options(problem.options, *self.stage_options())
        if reason:
            dof = problem.checker.dof
            return PlanResult.failed(Status.BAD_INPUT, reason, dof, planner=self.name)
        only = {f.name for f in dataclasses.fields(self.search.options)}
        coarse = with_overrides(self.search.options, problem.options).search_resolution
        if problem.resolution >= coarse:
            result = self._stages(problem, only, t0)[0]
            return self._finish(result, problem, t0) or result
        result, paths = self._stages(dataclasses.replace(problem, resolution=coarse), only, t0)
        if not result.solved:
            return result
        finished = self._finish(result, problem, t0)
        if finished is not None:
            return finished
        t1 = time.perf_counter()
        checker = CountingChecker(problem.checker)
        ok = next((i for i in range(len(paths) - 1, -1, -1)
                   if path_valid(checker, paths[i][1], problem.resolution)), None)  # fmt: skip
        stats = result.stats
        stats.configs_checked += checker.count
        stats.seconds["recheck"] = time.perf_counter() - t1
        if ok is None:
            again = self._stages(problem, only, t0)[0]
            again.stats.seconds["recheck"] = stats.seconds["recheck"]
            again.stats.configs_checked += stats.configs_checked
            return self._finish(again, problem, t0) or again
        for name, _ in paths[ok + 1 :]:
            stats.lengths[name] = path_length(paths[ok][1])
        result = dataclasses.replace(result, waypoints=paths[ok][1])
        return self._finish(result, problem, t0) or result

    def _finish(self, result: PlanResult, problem: PlanProblem, t0: float) -> PlanResult | None:
        """The finisher's path when it vouches for it at `problem.resolution`; else None (its
        time and checks still go into `result`'s stats)."""
        left = _time_left(problem, t0)
        if self.finisher is None or not result.solved or (left is not None and left <= 0):
            return None
        budget = dataclasses.replace(problem.budget, max_seconds=left)
        done = self.finisher.finish(result.waypoints, dataclasses.replace(problem, budget=budget))
        stats = result.stats
        stats.configs_checked += done.stats.configs_checked
        for name, seconds in done.stats.seconds.items():  # a second try adds to the first
            stats.seconds[name] = stats.seconds.get(name, 0.0) + seconds
        if not done.solved:
            return None
        stats.lengths.update(done.stats.lengths)
        return dataclasses.replace(result, waypoints=done.waypoints)

    def _stages(self, problem: PlanProblem, only: set[str], t0: float):
        """Search and refine at `problem.resolution`: the result and each stage's path."""
        left = _time_left(problem, t0)
        if left is not None and left <= 0:
            reason = "budget used up before a path passed the re-check"
            dof = problem.checker.dof
            return PlanResult.failed(Status.BUDGET_EXHAUSTED, reason, dof, planner=self.name), []
        budget = dataclasses.replace(problem.budget, max_seconds=left)
        options = {k: v for k, v in problem.options.items() if k in only}
        sub = dataclasses.replace(problem, options=options, budget=budget)
        result = dataclasses.replace(self.search.plan(sub), planner=self.name)
        if not result.solved:
            return result, []
        stats, path = result.stats, result.waypoints
        paths = [("search", path)]
        for refiner in self.refiners:
            left = _time_left(problem, t0)
            if left is not None and left <= 0:
                break
            budget = dataclasses.replace(problem.budget, max_seconds=left)
            step = refiner.refine(path, dataclasses.replace(problem, budget=budget))
            path = step.waypoints
            paths.append((refiner.name, path))
            stats.configs_checked += step.stats.configs_checked
            stats.seconds.update(step.stats.seconds)
            stats.lengths.update(step.stats.lengths)
        return dataclasses.replace(result, waypoints=path), paths


def _time_left(problem: PlanProblem, t0: float) -> float | None:
    if problem.budget.max_seconds is None:
        return None
    return problem.budget.max_seconds - (time.perf_counter() - t0)


def _pick(kind: type, options: dict[str, Any]) -> Any:
    """An options object of `kind` from the entries of `options` that it has."""
    names = {f.name for f in dataclasses.fields(kind)}
    return kind(**{k: v for k, v in options.items() if k in names})


def _astar(**options: Any) -> Planner:
    return LatticeAStar(dataclasses.replace(CLASSIC, **options), "astar")


def _improved(**options: Any) -> Planner:
    return LatticeAStar(LatticeOptions(**options), "improved-astar")


DE_ASTAR_DEFAULTS: dict[str, Any] = {"rounds": 0, "weight": 2.0}
"""Where de-astar differs from its stages' own defaults: tightening does what the random
shortcut rounds did, better and cheaper (MBM, 395 problems: the same mean lengths or shorter
at fewer configurations checked), so only the greedy shortcut pass runs; the lattice's
heuristic weight is 2 (improved-astar's 3 finds its first path sooner, but routes that end
longer after refinement: MBM box mean length 4.68 -> 4.54, table_pick 5.684 -> 5.677, at the
same median time)."""


def _de_astar(**options: Any) -> Planner:
    kinds = (HybridOptions, ShortcutOptions, DEOptions, TightenOptions)
    reason = unknown_options(options, *(k() for k in kinds))
    if reason:
        raise ValueError(reason)
    search, cut, de, taut = (_pick(k, {**DE_ASTAR_DEFAULTS, **options}) for k in kinds)
    refiners = [Shortcutter(cut), DERefiner(de)]
    return Pipeline("de-astar", HybridSearch(search), refiners, Tightener(taut))


def _rrt(**options: Any) -> Planner:
    return RRTConnect(RRTOptions(**options))


def _ompl(**options: Any) -> Planner:
    from picksim.planner.arm.ompl_rrtconnect import OmplOptions, OmplRRTConnect

    return OmplRRTConnect(OmplOptions(**options))


PLANNERS: dict[str, Callable[..., Planner]] = {
    "astar": _astar,
    "improved-astar": _improved,
    "de-astar": _de_astar,
    "rrt-connect": _rrt,
}
try:
    import ompl  # noqa: F401

    PLANNERS["ompl-rrtconnect"] = _ompl
except ImportError:
    pass


def make_planner(name: str, **options: Any) -> Planner:
    """The planner registered as `name`, built with `options` (ValueError if either is wrong)."""
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r} (known: {', '.join(PLANNERS)})")
    try:
        return PLANNERS[name](**options)
    except TypeError as exc:
        raise ValueError(f"planner {name!r}: {exc}") from None
