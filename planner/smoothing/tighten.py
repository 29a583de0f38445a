"""Path tightening: pull every interior waypoint toward the chord of its neighbours (a taut string).

Shortcuts jump between points of the path; what they leave bends at arbitrary points, away from
the obstacles that force the bend. Tightening subdivides the path (segments of at most the
first of `max_segments` rad), then, for `tighten_rounds` rounds, moves every other interior
vertex (odd ones, then even ones, so each move sees fixed neighbours) toward its projection on
the chord between its neighbours (or, where that is blocked, toward their midpoint), by the
largest of `fractions` whose two new edges pass the coarse screen; then again at the next,
finer, segment length. The length never grows: |a - q| + |q - b| is convex in q and smallest
on the chord. A vertex that found no free move is not tried again until a neighbour moves.

Pulling straightens a run between two bends only round by round (each vertex moves to its
neighbours' chord); a greedy shortcut over the settled vertices straightens it at once. So the
settled path is shortcut (`shortcut.greedy_pass`) and pulled again at `repass_segments`
(`repass_rounds` each); the shorter of the two is the result. The greedy pass only screens
its shortcuts: the second pass's dense check covers them. MBM, with de-astar's lattice
weight 2: table_pick mean length 5.677 -> 5.649, bookshelf_thin 6.08 -> 5.94, for 1-3 ms.

Validity: the moves are screened at `screen_resolution`; the result is then checked at the
problem's resolution (or `dense_resolution`, whichever is finer) in one call, and the vertices
of every failing segment step back to where they were one round earlier (their neighbours'
segments are checked again), until every segment passes. Vertices back at round 0 lie on the
input path, so the worst case is the input path (cut into pieces).

The defaults cost about as many checks as the random shortcut rounds they replace in de-astar;
scripts/bench_mbm.py's ablation gives the length each stage leaves on every MBM scenario.
"""

from __future__ import annotations

import dataclasses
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
    with_overrides,
)
from picksim.planner.collision.sphere_checker import packed_models
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.smoothing.pull_core import pull_level
from picksim.planner.smoothing.shortcut import EdgeChecks, greedy_pass


@dataclass(frozen=True)
class TightenOptions:
    """Rounds per level, the longest segment at each level (L2, rad, coarse to fine), move
    fractions tried (largest first), screening step and the finest final check step
    (max-norm, rad); the levels and rounds of the pass after the greedy shortcut (() : none)."""

    tighten_rounds: int = 3
    max_segments: tuple[float, ...] = (0.4, 0.2)
    fractions: tuple[float, ...] = (1.0,)
    screen_resolution: float = 1.0 / 32.0
    dense_resolution: float = DEFAULT_EDGE_RESOLUTION_RAD
    repass_segments: tuple[float, ...] = (0.2, 0.1)
    repass_rounds: int = 2

    def __post_init__(self) -> None:
        if self.tighten_rounds < 0:
            raise ValueError(f"tighten_rounds must be >= 0, got {self.tighten_rounds}")
        if not self.max_segments or not all(m > 0 for m in self.max_segments):
            raise ValueError(f"max_segments must be > 0, got {self.max_segments}")
        if not self.fractions or not all(0 < f <= 1 for f in self.fractions):
            raise ValueError(f"fractions must be in (0, 1], got {self.fractions}")
        if not (self.screen_resolution > 0 and self.dense_resolution > 0):
            raise ValueError("screen_resolution and dense_resolution must be > 0")
        if self.repass_rounds < 0 or not all(m > 0 for m in self.repass_segments):
            raise ValueError("repass_rounds must be >= 0 and repass_segments > 0")


def split_counts(path: np.ndarray, max_segment: float) -> np.ndarray:
    """How many equal pieces each segment needs to be at most `max_segment` long."""
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    return np.maximum(np.ceil(lengths / max_segment).astype(np.int64), 1)


def subdivide(path: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """The same polyline with segment i cut into counts[i] equal pieces; `path` (K, dof), or
    (R, K, dof) for R polylines cut the same way."""
    seg = np.repeat(np.arange(len(counts)), counts)
    first = np.repeat(np.cumsum(counts) - counts, counts)
    frac = ((np.arange(len(seg)) - first + 1) / np.repeat(counts, counts))[:, None]
    a, b = path[..., seg, :], path[..., seg + 1, :]
    pieces = np.where(frac == 1.0, b, a + (b - a) * frac)  # the old vertices exactly
    return np.concatenate([path[..., :1, :], pieces], axis=-2)


def _chord_targets(a: np.ndarray, q: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The point of each chord a -> b closest to q."""
    ab = b - a
    t = ((q - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-300)
    return a + np.clip(t, 0.0, 1.0)[:, None] * ab


def _pull(p: np.ndarray, fresh: np.ndarray, checker: CountingChecker, opts: TightenOptions,
          first: int) -> bool:  # fmt: skip
    """One half round in place: vertices first, first + 2, ... move toward their chords (that
    straightens) or, where that is blocked or nil, toward their neighbours' midpoint (that
    slides along the path); neither lengthens it (convexity). Each takes the largest fraction
    whose two edges pass the screen: one batched call per (direction, fraction) for the
    vertices still unmoved (a failing edge is cheap: it stops at its first collision)."""
    idx = np.arange(first, len(p) - 1, 2)
    a, q, b = p[idx - 1], p[idx], p[idx + 1]
    steps = (_chord_targets(a, q, b) - q, 0.5 * (a + b) - q)
    big = [np.abs(s).max(axis=1) > 1e-6 for s in steps]
    todo = fresh[idx] & (big[0] | big[1])
    if not todo.any():
        return False
    fresh[idx[todo]] = False
    moved = False
    for step, nonzero in zip(steps, big, strict=True):
        for fraction in opts.fractions:
            sel = np.flatnonzero(todo & nonzero)
            if len(sel) == 0:
                break
            cand = q[sel] + fraction * step[sel]
            ok = checker.edges_valid(
                np.concatenate([a[sel], cand]), np.concatenate([cand, b[sel]]),
                opts.screen_resolution,
            )  # fmt: skip
            ok = ok[: len(sel)] & ok[len(sel) :]
            if not ok.any():
                continue
            won = idx[sel[ok]]
            p[won] = cand[ok]
            todo[sel[ok]] = False
            fresh[won] = fresh[won - 1] = fresh[won + 1] = True
            moved = True
    return moved


def pull_rounds(path: np.ndarray, checker: CountingChecker, opts: TightenOptions) -> np.ndarray:
    """(R + 1, K, dof): the subdivided path and its vertices after each pulling round.

    Coarse to fine: `tighten_rounds` rounds at each of `max_segments`; going finer cuts the
    current path's long segments, and every earlier round's path the same way (so each row
    is still that round's polyline, and row 0 still lies on the input path)."""
    history = subdivide(path, split_counts(path, opts.max_segments[0]))[None]
    for level, max_segment in enumerate(opts.max_segments):
        if level:
            history = subdivide(history, split_counts(history[-1], max_segment))
        rows = _level_rounds(history[-1].copy(), checker, opts)
        if len(rows):
            history = np.concatenate([history, rows])
    return history


def _level_rounds(p: np.ndarray, checker: CountingChecker, opts: TightenOptions) -> np.ndarray:
    """(R, K, dof): p after each pulling round of one level that moved something; compiled
    (`pull_core`) when the checker is made of sphere models, else the batched `_pull`."""
    packed = packed_models(checker.inner)
    if packed is not None and opts.tighten_rounds > 0:
        fractions = np.asarray(opts.fractions, dtype=float)
        rows, asked = pull_level(p, opts.tighten_rounds, fractions, opts.screen_resolution,
                                 *packed)  # fmt: skip
        checker.count += int(asked)
        return rows
    fresh = np.ones(len(p), dtype=bool)  # moved, or a neighbour moved, since its last try
    rows = []
    for _ in range(opts.tighten_rounds):
        moved = _pull(p, fresh, checker, opts, 1)
        moved = _pull(p, fresh, checker, opts, 2) or moved
        if not moved:
            break
        rows.append(p.copy())
    return np.array(rows).reshape(len(rows), *p.shape)


def settle(history: np.ndarray, checker: CountingChecker, resolution: float) -> np.ndarray | None:
    """The last round's path with the vertices of failing segments stepped back a round at a
    time until every segment passes at `resolution`; None if even round 0 fails there."""
    level = np.full(history.shape[1], len(history) - 1)
    p = history[-1].copy()
    ok = checker.edges_valid(p[:-1], p[1:], resolution)
    while not ok.all():
        bad = np.flatnonzero(~ok)
        verts = np.unique(np.concatenate([bad, bad + 1]))
        verts = verts[level[verts] > 0]
        if len(verts) == 0:
            return None
        level[verts] -= 1
        p[verts] = history[level[verts], verts]
        segs = np.unique(np.clip(np.concatenate([verts - 1, verts]), 0, len(p) - 2))
        ok[segs] = checker.edges_valid(p[segs], p[segs + 1], resolution)
    return p


class Tightener:
    """`Finisher` (and `Refiner`): a taut version of the path, checked at the problem's
    resolution."""

    def __init__(self, options: TightenOptions | None = None, name: str = "tighten"):
        self.options = options or TightenOptions()
        self.name = name

    def finish(self, path: np.ndarray, problem: PlanProblem) -> PlanResult:
        """SOLVED with a path that passed the check at the problem's resolution (the taut one;
        at worst the input cut into pieces); failed when even the input fails there (or is a
        single waypoint)."""
        t0 = time.perf_counter()
        opts = with_overrides(self.options, problem.options)
        checker = CountingChecker(problem.checker)
        res = min(problem.resolution, opts.dense_resolution)
        taut = settle(pull_rounds(path, checker, opts), checker, res) if len(path) > 1 else None
        if taut is not None and len(taut) > 2 and opts.repass_segments and opts.repass_rounds:
            # screened only: the second pass's `settle` checks its result densely, and keeps
            # the first pass's path where even the cut fails there (MBM: table_pick median
            # 10.9 -> 7.7 ms, box 11.5 -> 9.3 ms; mean length 5.649 -> 5.650, 4.486 -> 4.497)
            screen = opts.screen_resolution
            cut = greedy_pass(taut, EdgeChecks(checker, screen, screen))
            again = dataclasses.replace(
                opts, max_segments=opts.repass_segments, tighten_rounds=opts.repass_rounds
            )
            second = settle(pull_rounds(cut, checker, again), checker, res)
            if second is not None and path_length(second) < path_length(taut):
                taut = second
        stats = PlanStats(configs_checked=checker.count)
        stats.seconds[self.name] = time.perf_counter() - t0
        if taut is None:
            why = "the input path fails the check at the problem's resolution"
            return PlanResult.failed(Status.NO_PATH, why, path.shape[1], stats=stats,
                                     planner=self.name)  # fmt: skip
        stats.lengths[self.name] = path_length(taut)
        return PlanResult(Status.SOLVED, taut, "", stats, self.name)

    def refine(self, path: np.ndarray, problem: PlanProblem) -> PlanResult:
        done = self.finish(path, problem)
        if done.solved:
            return done
        stats = done.stats
        stats.lengths[self.name] = path_length(path)
        return PlanResult(Status.SOLVED, path, "", stats, self.name)
