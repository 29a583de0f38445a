"""Path shortcutting: a greedy pass over waypoints, then random partial shortcuts.

Greedy: from each kept waypoint jump to the farthest later waypoint reachable by a straight edge.
Random: pick two points on the path (uniform in arc length, drawn from the problem's Generator),
try the straight edge between them; a batch of such candidates goes to one `edges_valid` call,
and the non-overlapping valid ones are applied, best gain first.
Every candidate is screened at the coarse `check_resolution`; an edge is kept only after it
passes the problem's resolution too, so the result, like the input, passes the dense re-check
(each of its segments is an input segment or a newly checked one).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from picksim.planner.arm.path import drop_repeats, path_length
from picksim.planner.arm.problem import (
    CountingChecker,
    PlanProblem,
    PlanResult,
    PlanStats,
    Status,
    with_overrides,
)


@dataclass(frozen=True)
class ShortcutOptions:
    """Greedy pass on/off, random rounds, candidates per round, coarse screening step (rad),
    and the relative gain under which a round counts as idle (two idle rounds in a row stop)."""

    greedy: bool = True
    rounds: int = 2
    batch: int = 8
    check_resolution: float = 1.0 / 32.0
    min_gain: float = 1e-3

    def __post_init__(self) -> None:
        if self.rounds < 0 or self.batch < 1 or not self.check_resolution > 0:
            raise ValueError("rounds must be >= 0, batch >= 1, check_resolution > 0")


class EdgeChecks:
    """Coarse-then-dense edge checks against one checker (one check when dense >= coarse)."""

    def __init__(self, checker: CountingChecker, coarse: float, dense: float):
        self.c, self.coarse, self.dense = checker, min(coarse, dense), dense

    def coarse_ok(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return self.c.edges_valid(a, b, self.coarse) if len(a) else np.zeros(0, bool)

    def dense_ok(self, a: np.ndarray, b: np.ndarray) -> bool:
        if self.dense <= self.coarse:
            return True  # already checked at this resolution by coarse_ok
        return bool(self.c.edges_valid(a[None], b[None], self.dense)[0])

    def dense_chain_ok(self, qs: np.ndarray) -> bool:
        """Every segment of the chain qs[0] -> qs[1] -> ... passes the dense check."""
        return bool(self.c.edges_valid(qs[:-1], qs[1:], self.dense).all())


def greedy_pass(path: np.ndarray, edges: EdgeChecks, chunk: int = 4) -> np.ndarray:
    """Keep the start; from each kept waypoint go to the farthest later one in straight sight.

    Candidates are screened far to near, `chunk` edges per call, so the search for the farthest
    one stops early instead of paying for every (long, valid) nearer edge."""
    out, i, n = [path[0]], 0, len(path)
    while i < n - 1:
        nxt = i + 1
        js = np.arange(n - 1, i + 1, -1)
        for c in range(0, len(js), chunk):
            part = js[c : c + chunk]
            ok = edges.coarse_ok(np.repeat(path[i][None], len(part), 0), path[part])
            hit = next((j for j in part[ok].tolist() if edges.dense_ok(path[i], path[j])), None)
            if hit is not None:
                nxt = hit
                break
        out.append(path[nxt])
        i = nxt
    return np.array(out)


def _point_at(path: np.ndarray, cum: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points at arc lengths t and the index of the segment each lies on."""
    seg = np.clip(np.searchsorted(cum, t, side="right") - 1, 0, len(path) - 2)
    span = np.maximum(cum[seg + 1] - cum[seg], 1e-300)
    frac = ((t - cum[seg]) / span)[:, None]
    return path[seg] + frac * (path[seg + 1] - path[seg]), seg


def random_round(path: np.ndarray, edges: EdgeChecks, rng: np.random.Generator, batch: int):
    """One batch of random partial shortcuts; the path with the valid ones applied."""
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    t = np.sort(rng.uniform(0.0, cum[-1], size=(batch, 2)), axis=1)
    pa, sa = _point_at(path, cum, t[:, 0])
    pb, sb = _point_at(path, cum, t[:, 1])
    gain = (t[:, 1] - t[:, 0]) - np.linalg.norm(pb - pa, axis=1)
    cand = np.flatnonzero((sb > sa) & (gain > 1e-9))
    if len(cand) == 0:
        return path
    ok = edges.coarse_ok(pa[cand], pb[cand])
    taken: list[int] = []
    for i in cand[ok][np.argsort(-gain[cand[ok]])].tolist():
        if any(sa[i] <= sb[j] and sa[j] <= sb[i] for j in taken):
            continue  # shortcuts sharing a segment would leave an unchecked piece of it
        # the two pieces of cut segments are new segments too: check them with the shortcut
        if edges.dense_chain_ok(np.array([path[sa[i]], pa[i], pb[i], path[sb[i] + 1]])):
            taken.append(i)
    if not taken:
        return path
    pieces, last = [], 0  # walk the path, splicing each taken shortcut in arc-length order
    for i in sorted(taken, key=lambda j: t[j, 0]):
        pieces += [path[last : sa[i] + 1], pa[i][None], pb[i][None]]
        last = sb[i] + 1
    pieces.append(path[last:])
    return drop_repeats(np.vstack(pieces))


class Shortcutter:
    """`Refiner`: shortens a valid path, keeping it valid at the problem's resolution."""

    def __init__(self, options: ShortcutOptions | None = None, name: str = "shortcut"):
        self.options = options or ShortcutOptions()
        self.name = name

    def refine(self, path: np.ndarray, problem: PlanProblem) -> PlanResult:
        t0 = time.perf_counter()
        opts = with_overrides(self.options, problem.options)
        checker = CountingChecker(problem.checker)
        edges = EdgeChecks(checker, opts.check_resolution, problem.resolution)
        rng = problem.rng()
        out = greedy_pass(path, edges) if opts.greedy and len(path) > 2 else path
        deadline = t0 + (problem.budget.max_seconds or np.inf)
        idle = 0
        for _ in range(opts.rounds):
            if len(out) < 3 or idle >= 2 or time.perf_counter() > deadline:
                break
            before = path_length(out)
            out = random_round(out, edges, rng, opts.batch)
            idle = idle + 1 if before - path_length(out) < opts.min_gain * before else 0
        stats = PlanStats(configs_checked=checker.count)
        stats.seconds[self.name] = time.perf_counter() - t0
        stats.lengths[self.name] = path_length(out)
        return PlanResult(Status.SOLVED, out, "", stats, self.name)
