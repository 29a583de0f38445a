"""The external baseline: OMPL's RRTConnect + simplifyMax, through the same validity checker.

Set up as in the reference table (../shared/benchmarks/README.md): a RealVectorStateSpace with the
checker's joint limits, one `valid` call per state from OMPL's StateValidityChecker, a discrete
motion check every 1/32 rad (L2, OMPL's convention), then `PathSimplifier.simplifyMax`. The path
is returned as OMPL made it: it is NOT re-checked at the problem's resolution (the benchmark
does that, for every planner), so its validity at 0.005 rad is OMPL's, not ours.
It plans to the first goal only. OMPL seeds one process-wide RNG once (`RNG.setSeed` before
any planner exists); later seeds cannot change it, so repeatability holds per process run,
not per query.
"""

from __future__ import annotations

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
    input_reason,
    unknown_options,
    with_overrides,
)

_seeded = False


@dataclass(frozen=True)
class OmplOptions:
    """Motion-check step (rad, L2), time limit when the problem sets none (s), simplify or not."""

    motion_resolution: float = 1.0 / 32.0
    default_seconds: float = 5.0
    simplify: bool = True


class OmplRRTConnect:
    """`Planner` running OMPL RRTConnect (+ simplifyMax) on a `ValidityChecker`."""

    def __init__(self, options: OmplOptions | None = None, name: str = "ompl-rrtconnect"):
        from ompl import util as ou  # the `baselines` extra; ImportError if absent

        ou.setLogLevel(ou.LOG_ERROR)
        self.options = options or OmplOptions()
        self.name = name

    def plan(self, problem: PlanProblem) -> PlanResult:
        from ompl import base as ob
        from ompl import geometric as og
        from ompl import util as ou

        global _seeded
        t0 = time.perf_counter()
        dof = problem.checker.dof
        reason = input_reason(problem) or unknown_options(problem.options, self.options)
        if reason:
            return PlanResult.failed(Status.BAD_INPUT, reason, dof, planner=self.name)
        opts = with_overrides(self.options, problem.options)
        if not _seeded:
            ou.RNG.setSeed(problem.seed + 1)  # OMPL rejects seed 0
            _seeded = True
        checker = CountingChecker(problem.checker)
        space = ob.RealVectorStateSpace(dof)
        bounds = ob.RealVectorBounds(dof)
        for i, (lo, hi) in enumerate(zip(checker.lower, checker.upper)):
            bounds.setLow(i, float(lo))
            bounds.setHigh(i, float(hi))
        space.setBounds(bounds)
        setup = og.SimpleSetup(space)
        buf = np.empty((1, dof))

        def is_valid(state) -> bool:
            for i in range(dof):
                buf[0, i] = state[i]
            return bool(checker.valid(buf)[0])

        setup.setStateValidityChecker(is_valid)
        si = setup.getSpaceInformation()
        si.setStateValidityCheckingResolution(opts.motion_resolution / space.getMaximumExtent())
        start, goal = space.allocState(), space.allocState()
        for i in range(dof):
            start[i], goal[i] = float(problem.start[i]), float(problem.goals[0, i])
        setup.setStartAndGoalStates(start, goal)
        setup.setPlanner(og.RRTConnect(si))
        seconds = problem.budget.max_seconds or opts.default_seconds
        solved = setup.solve(seconds)
        t1 = time.perf_counter()
        stats = PlanStats(0, checker.count, {"search": t1 - t0})
        if not setup.haveExactSolutionPath():
            return PlanResult.failed(Status.BUDGET_EXHAUSTED, f"OMPL: {solved}", dof,
                                     stats=stats, planner=self.name)  # fmt: skip
        path = setup.getSolutionPath()
        stats.lengths["search"] = path_length(_waypoints(path, dof))
        if opts.simplify:
            og.PathSimplifier(si).simplifyMax(path)
            stats.seconds["shortcut"] = time.perf_counter() - t1
        waypoints = _waypoints(path, dof)
        stats.configs_checked = checker.count
        if opts.simplify:
            stats.lengths["shortcut"] = path_length(waypoints)
        return PlanResult(Status.SOLVED, waypoints, "", stats, self.name)


def _waypoints(path, dof: int) -> np.ndarray:
    n = path.getStateCount()
    return np.array([[path.getState(k)[i] for i in range(dof)] for k in range(n)])
