"""The product arm search: the paper's improved lattice A* first; where it stalls, RRT-Connect.

The lattice search is fast where free space is wide (most picking queries, the MBM table and
shelf problems) but incomplete where a passage is narrower than its 0.4 rad step (a thin shelf,
a cage's bars). It gets `stall_expansions` expansions; if it has not solved the query by then
(or the lattice has no path), RRT-Connect takes over on the same checker with what is left of
the query's budget. Both count work (an expansion is a lattice node or an RRT iteration), so
the outcome never depends on the machine's load.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

from picksim.planner.arm.lattice_astar import LatticeAStar, LatticeOptions
from picksim.planner.arm.problem import PlanProblem, PlanResult, PlanStats, Status, unknown_options
from picksim.planner.arm.rrt_connect import RRTConnect, RRTOptions


@dataclass(frozen=True)
class HybridOptions(LatticeOptions):
    """The lattice's options, plus when it counts as stalled and RRT-Connect's step and cap.

    The lattice solves every MBM problem it solves within 393 expansions (median 10-30), so
    500 leaves them all to it. RRT-Connect's step is OMPL's rule (`RRTOptions`)."""

    stall_expansions: int = 500
    range: float | None = None
    rrt_iterations: int = 20000

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.stall_expansions < 0:
            raise ValueError(f"stall_expansions must be >= 0, got {self.stall_expansions}")
        RRTOptions(self.range, self.rrt_iterations, self.search_resolution)  # validates them


class HybridSearch:
    """`Planner`: lattice A*, then RRT-Connect when the lattice stalls (module docstring)."""

    def __init__(self, options: HybridOptions | None = None, name: str = "hybrid-search"):
        self.options = options or HybridOptions()
        self.name = name

    def plan(self, problem: PlanProblem) -> PlanResult:
        t0 = time.perf_counter()
        reason = unknown_options(problem.options, self.options)
        try:
            opts = dataclasses.replace(self.options, **dict(problem.options))
        except (TypeError, ValueError) as exc:
            reason = reason or str(exc)
        if reason:
            return PlanResult.failed(
                Status.BAD_INPUT, reason, problem.checker.dof, planner=self.name
            )
        lattice_fields = {f.name for f in dataclasses.fields(LatticeOptions)}
        lattice = LatticeAStar(
            LatticeOptions(**{k: getattr(opts, k) for k in lattice_fields}), self.name
        )
        b = problem.budget
        cap = opts.stall_expansions
        if b.max_expansions is not None:
            cap = min(cap, b.max_expansions)
        first = lattice.plan(
            dataclasses.replace(
                problem, options={}, budget=dataclasses.replace(b, max_expansions=cap)
            )
        )
        if first.solved or first.status is Status.BAD_INPUT:
            return first
        left_exp = None if b.max_expansions is None else b.max_expansions - first.stats.expanded
        left_s = None if b.max_seconds is None else b.max_seconds - (time.perf_counter() - t0)
        if (left_exp is not None and left_exp <= 0) or (left_s is not None and left_s <= 0):
            return first
        rrt = RRTConnect(RRTOptions(opts.range, opts.rrt_iterations, opts.search_resolution))
        second = rrt.plan(
            dataclasses.replace(
                problem,
                options={},
                budget=dataclasses.replace(b, max_expansions=left_exp, max_seconds=left_s),
            )
        )
        stats = PlanStats(
            first.stats.expanded + second.stats.expanded,
            first.stats.configs_checked + second.stats.configs_checked,
            {"search": first.stats.total_seconds, "rrt": second.stats.total_seconds},
        )
        if second.solved:
            stats.lengths["search"] = second.stats.lengths["search"]
            return PlanResult(Status.SOLVED, second.waypoints, "", stats, self.name)
        why = f"lattice: {first.reason}; rrt-connect: {second.reason}"
        return PlanResult.failed(second.status, why, problem.checker.dof, stats=stats,
                                 planner=self.name)  # fmt: skip
