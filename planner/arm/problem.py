"""A joint-space planning query and its typed outcome, shared by every arm planner and refiner.

OMPL's split, in small: the checker is the space + validity, `PlanProblem` the problem definition
(start, goals, budget = termination condition, seed), a `Planner` the algorithm. Planners never
raise on bad queries: `input_reason` names what is wrong and they return BAD_INPUT with it.

Counting conventions (`PlanStats`):
- `expanded`: lattice nodes expanded by the search (0 for samplers);
- `configs_checked`: configurations handed to the checker (`valid` and `clearance` count one per
  row, an edge counts the samples its resolution implies, endpoints included), so planners and
  stages compare on the same unit whatever the checker does internally (early exits included);
- `seconds[stage]` and `lengths[stage]`: wall time of each stage and the joint-space length of the
  path after it (stages in order: "search", then refiners such as "shortcut", "de").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numba as nb
import numpy as np

from picksim.planner.budget import Budget, Status
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD, ValidityChecker

__all__ = [
    "Budget",
    "CountingChecker",
    "Finisher",
    "PlanProblem",
    "PlanResult",
    "PlanStats",
    "Planner",
    "Refiner",
    "Status",
    "input_reason",
    "query_options",
]


@dataclass(frozen=True)
class PlanProblem:
    """From `start` to any of `goals` ((G, dof); one (dof,) goal is accepted) with `checker`.

    `resolution` is the max-norm step at which every path a planner of ours returns is re-checked
    (0.005 rad, the MBM convention). `options` overrides planner options for this query only,
    by field name (e.g. {"step": 0.15}); a key no stage knows is bad input.
    """

    checker: ValidityChecker
    start: np.ndarray
    goals: np.ndarray
    budget: Budget = Budget()
    seed: int = 0
    resolution: float = DEFAULT_EDGE_RESOLUTION_RAD
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", np.asarray(self.start, dtype=np.float64).ravel())
        goals = np.asarray(self.goals, dtype=np.float64)
        object.__setattr__(self, "goals", goals.reshape(1, -1) if goals.ndim == 1 else goals)

    def rng(self) -> np.random.Generator:
        """The query's one source of randomness (a fresh Generator: same seed, same draws)."""
        return np.random.default_rng(self.seed)


@dataclass
class PlanStats:
    """Search and check counts plus per-stage seconds and path lengths (see module docstring)."""

    expanded: int = 0
    configs_checked: int = 0
    seconds: dict[str, float] = field(default_factory=dict)
    lengths: dict[str, float] = field(default_factory=dict)

    @property
    def total_seconds(self) -> float:
        return float(sum(self.seconds.values()))


@dataclass(frozen=True)
class PlanResult:
    """`waypoints` (K, dof) run from the start to the goal reached; empty unless solved."""

    status: Status
    waypoints: np.ndarray
    reason: str = ""
    stats: PlanStats = field(default_factory=PlanStats)
    planner: str = ""

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED

    @classmethod
    def failed(cls, status: Status, reason: str, dof: int, **kw: Any) -> PlanResult:
        return cls(status, np.zeros((0, dof)), reason, **kw)


class Planner(Protocol):
    """Finds a path for a problem; never raises for a bad query (BAD_INPUT says why)."""

    name: str

    def plan(self, problem: PlanProblem) -> PlanResult: ...


class Refiner(Protocol):
    """Improves a valid path; returns the input path (still SOLVED) when it cannot improve it."""

    name: str

    def refine(self, path: np.ndarray, problem: PlanProblem) -> PlanResult: ...


class Finisher(Protocol):
    """Improves a path and checks the result at `problem.resolution` itself: SOLVED means the
    returned path passed that check; failed means it could not vouch for any path (its input
    fails there) and the caller re-checks what it has."""

    name: str

    def finish(self, path: np.ndarray, problem: PlanProblem) -> PlanResult: ...


def input_reason(problem: PlanProblem) -> str:
    """Why `problem` cannot be planned ("" if it can): shapes, limits, collisions, budget."""
    c, dof = problem.checker, problem.checker.dof
    if problem.start.shape != (dof,) or problem.goals.ndim != 2 or problem.goals.shape[1] != dof:
        return f"start {problem.start.shape} and goals {problem.goals.shape} must have {dof} joints"
    if len(problem.goals) == 0:
        return "no goal given"
    if not (np.isfinite(problem.start).all() and np.isfinite(problem.goals).all()):
        return "start and goals must be finite"
    b = problem.budget
    if b.max_expansions is not None and b.max_expansions < 0:
        return f"max_expansions must be >= 0, got {b.max_expansions}"
    if b.max_seconds is not None and not b.max_seconds > 0:
        return f"max_seconds must be > 0, got {b.max_seconds}"
    if not problem.resolution > 0:
        return f"resolution must be > 0, got {problem.resolution}"
    lo, hi = np.asarray(c.lower), np.asarray(c.upper)
    if ((problem.start < lo) | (problem.start > hi)).any():
        return "start is outside the joint limits"
    outside = ((problem.goals < lo) | (problem.goals > hi)).any(axis=1)
    if outside.all():
        return "goal is outside the joint limits" if len(outside) == 1 else "every goal is outside"
    ok = c.valid(np.vstack([problem.start, problem.goals]))
    if not ok[0]:
        return "start is in collision"
    if not (ok[1:] & ~outside).any():
        return "goal is in collision" if len(outside) == 1 else "every goal is in collision"
    return ""


def query_options(problem: PlanProblem, options: Any) -> tuple[Any, str]:
    """`options` with the query's overrides, and why the query is bad input ("" if it is not):
    `input_reason`, an override no field of `options` has, or a value `options` rejects."""
    reason = input_reason(problem) or unknown_options(problem.options, options)
    try:
        return with_overrides(options, problem.options), reason
    except ValueError as exc:
        return options, reason or str(exc)


def edge_samples(a: np.ndarray, b: np.ndarray, resolution: float) -> int:
    """How many configurations `edges_valid` samples on the segments a->b (endpoints included)."""
    a = np.asarray(a, dtype=np.float64).reshape(len(a), -1)
    return _edge_samples(a, np.asarray(b, dtype=np.float64).reshape(a.shape), float(resolution))


@nb.njit(cache=True)
def _edge_samples(a, b, resolution):
    """Compiled: this runs on every edge check, where numpy's per-call overhead dominated."""
    total = 0
    for e in range(a.shape[0]):
        span = 0.0
        for d in range(a.shape[1]):
            span = max(span, abs(b[e, d] - a[e, d]))
        total += int(np.ceil(span / resolution)) + 1
    return total


class CountingChecker:
    """A checker that forwards to another and counts the configurations it was asked about."""

    def __init__(self, inner: ValidityChecker) -> None:
        self.inner = inner
        self.count = 0

    @property
    def dof(self) -> int:
        return self.inner.dof

    @property
    def lower(self) -> np.ndarray:
        return self.inner.lower

    @property
    def upper(self) -> np.ndarray:
        return self.inner.upper

    def valid(self, qs: np.ndarray) -> np.ndarray:
        self.count += len(qs)
        return self.inner.valid(qs)

    def clearance(self, qs: np.ndarray) -> np.ndarray:
        self.count += len(qs)
        return self.inner.clearance(qs)

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        if len(a):
            self.count += edge_samples(a, b, resolution)
        return self.inner.edges_valid(a, b, resolution)


def with_overrides(options: Any, overrides: Mapping[str, Any]) -> Any:
    """`options` (a frozen dataclass) with the keys of `overrides` that it has replaced."""
    known = {f.name for f in dataclasses.fields(options)}
    return dataclasses.replace(options, **{k: v for k, v in overrides.items() if k in known})


def unknown_options(overrides: Mapping[str, Any], *options: Any) -> str:
    """A reason naming override keys that none of `options` has ("" if all are known)."""
    known = {f.name for o in options for f in dataclasses.fields(o)}
    extra = sorted(set(overrides) - known)
    if not extra:
        return ""
    return f"unknown option(s) {', '.join(extra)} (known: {', '.join(sorted(known))})"
