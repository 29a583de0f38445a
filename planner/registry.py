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

Plugins. Other installed distributions add planners through the entry-point group
`picksim.planners` (`planner.plugins`): `name = "module:factory"`, `factory(**options)` returns
a Planner. `planner_names`, `make_planner`, `--planner` of `picksim run` / `eval` / `mbm-bench`
and `picksim planners` (`catalog`) see them beside the built-ins (PLANNERS holds only those):
- a plugin named like a built-in is "shadowed": the built-in wins and `catalog` lists the
  plugin as shadowed, with the reason; of two plugins with one name, the first distribution on
  sys.path wins the same way;
- a plugin that fails to import, or whose factory raises or returns no planner when built with
  no options, is "broken": `catalog` lists it with a one-line reason, and naming it is a
  one-line ValueError (`planner_error`; exit 2 on the command line); built-ins never load it;
- no plugin module is imported until it is listed or named; each process (evaluation workers
  too) reads the metadata itself, once, so workers resolve the same names.
A planner's description is the first line of its factory's docstring (else its class's).

The protocol (`planner.arm.problem`). `plan(problem)` receives a PlanProblem:
- `checker` (`planner.collision.validity.ValidityChecker`): `dof`, `lower`/`upper` limits and
  batched calls: `valid(qs (N, dof)) -> (N,) bool`, `edges_valid(a, b (N, dof), resolution)`
  (each straight segment sampled at `resolution`, max-norm), `clearance(qs) -> (N,) m`. Ask for
  many configurations or edges per call; a call per configuration is what makes planners slow;
- `start` (dof,) and `goals` (G, dof): reaching any one goal solves the query;
- `resolution` (rad, 0.005 by default): the returned path must pass
  `path.path_valid(checker, waypoints, resolution)`; the episode re-checks it, MuJoCo then judges
  the motion. Check edges at this step, or re-check the path before returning it;
- `budget`: `max_expansions` is the work allowed (expansions, iterations: the planner's unit),
  so an outcome never depends on machine load; `max_seconds` is only a safety net;
- `options`: per-query overrides by option name (an unknown one is BAD_INPUT);
- `seed`, `rng()`: the only randomness (same seed, same path).
It returns a PlanResult: `status` SOLVED, NO_PATH (proven only: a sampler cannot prove it, it
runs out of budget), BUDGET_EXHAUSTED or BAD_INPUT (`input_reason`, `query_options`), `waypoints`
(K, dof) from the start to the goal reached (empty unless solved), a one-line `reason`, and
`stats` (PlanStats: `configs_checked` counted with CountingChecker, seconds and lengths per
stage); it never raises for a bad query. `scripts/example_planner.py` is a small planner that
keeps all of this, with the pyproject lines that package it as a plugin.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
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
from picksim.planner.plugins import Plugin, PluginError, build, discover, load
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
    """Classic lattice A* (0.4 rad): axis moves, optimal (w = 1), eager checks, one way."""
    return LatticeAStar(dataclasses.replace(CLASSIC, **options), "astar")


def _improved(**options: Any) -> Planner:
    """Lazy, weighted (w = 3), bidirectional lattice A* with diagonal moves and shots."""
    return LatticeAStar(LatticeOptions(**options), "improved-astar")


DE_ASTAR_DEFAULTS: dict[str, Any] = {"rounds": 0, "weight": 2.0}
"""Where de-astar differs from its stages' own defaults: tightening does what the random
shortcut rounds did, better and cheaper (MBM, 395 problems: the same mean lengths or shorter
at fewer configurations checked), so only the greedy shortcut pass runs; the lattice's
heuristic weight is 2 (improved-astar's 3 finds its first path sooner, but routes that end
longer after refinement: MBM box mean length 4.68 -> 4.54, table_pick 5.684 -> 5.677, at the
same median time)."""


def _de_astar(**options: Any) -> Planner:
    """improved-astar (RRT-Connect where it stalls), shortcut, DE, tightening (default)."""
    kinds = (HybridOptions, ShortcutOptions, DEOptions, TightenOptions)
    reason = unknown_options(options, *(k() for k in kinds))
    if reason:
        raise ValueError(reason)
    search, cut, de, taut = (_pick(k, {**DE_ASTAR_DEFAULTS, **options}) for k in kinds)
    refiners = [Shortcutter(cut), DERefiner(de)]
    return Pipeline("de-astar", HybridSearch(search), refiners, Tightener(taut))


def _rrt(**options: Any) -> Planner:
    """Our RRT-Connect alone, on the batched checker (de-astar's fallback stage)."""
    return RRTConnect(RRTOptions(**options))


def _ompl(**options: Any) -> Planner:
    """OMPL RRTConnect + simplifyMax (the `baselines` extra)."""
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


BUILT_IN = "built-in"


def _plugins() -> dict[str, Plugin]:
    """The plugin that each name not taken by a built-in means (the first one on sys.path)."""
    out: dict[str, Plugin] = {}
    for p in discover():
        if p.name not in PLANNERS:
            out.setdefault(p.name, p)
    return out


def planner_names() -> list[str]:
    """Every name `make_planner` may accept: the built-ins, then the plugins' (none imported)."""
    return [*PLANNERS, *sorted(_plugins())]


def make_planner(name: str, **options: Any) -> Planner:
    """The planner registered as `name`, built with `options` (ValueError if either is wrong,
    or if `name` is a plugin that cannot be imported or built: one line saying why)."""
    if name in PLANNERS:
        try:
            return PLANNERS[name](**options)
        except TypeError as exc:
            raise ValueError(f"planner {name!r}: {exc}") from None
    plugin = _plugins().get(name)
    if plugin is None:
        raise ValueError(f"unknown planner {name!r} (known: {', '.join(planner_names())})")
    what = f"planner {name!r} (plugin of {plugin.origin})"
    try:
        load(plugin)
    except PluginError as exc:
        raise ValueError(f"{what} is broken: {exc}") from None
    try:
        return build(plugin, options)
    except PluginError as exc:  # with options given, they may be what is wrong
        raise ValueError(f"{what} {'failed' if options else 'is broken'}: {exc}") from None


def planner_error(name: str) -> str:
    """Why `name` cannot be used ("" if it can): unknown, or a plugin that fails to import or to
    build with no options (that plugin is imported; built-ins are not built)."""
    if name in PLANNERS:
        return ""
    try:
        make_planner(name)
    except ValueError as exc:
        return str(exc)
    return ""


@dataclass(frozen=True)
class PlannerInfo:
    """One line of `picksim planners`: `status` is "ok", "broken" or "shadowed" (`reason`)."""

    name: str
    origin: str
    description: str
    status: str = "ok"
    reason: str = ""


def describe(obj: Any, *more: Any) -> str:
    """The first docstring line of the first of `obj`, `more` that has one ("" if none)."""
    for o in (obj, *more):
        doc = (getattr(o, "__doc__", None) or "").strip()
        if doc:
            return doc.splitlines()[0].strip()
    return ""


def catalog() -> list[PlannerInfo]:
    """Every planner, built-ins first, then every plugin by name: usable ones built once with no
    options (to test them and read their description), clashing ones reported, not loaded."""
    out = [PlannerInfo(n, BUILT_IN, describe(f)) for n, f in PLANNERS.items()]
    usable = _plugins()
    for p in sorted(discover(), key=lambda p: p.name):
        if usable.get(p.name) != p:
            by = "the built-in" if p.name in PLANNERS else f"the plugin of {usable[p.name].origin}"
            why = f"name taken by {by}; this plugin is not used"
            out.append(PlannerInfo(p.name, p.origin, "", "shadowed", why))
            continue
        try:
            planner = build(p, {})
        except PluginError as exc:
            out.append(PlannerInfo(p.name, p.origin, "", "broken", str(exc)))
            continue
        out.append(PlannerInfo(p.name, p.origin, describe(load(p), type(planner))))
    return out
