"""A* over an implicit joint lattice: nodes root + step * k (k integer), never materialised.

- One lattice per root: the start (root 0) and each goal (roots 1..G), so start and goals are
  exact nodes of their own lattice and never snapped. Nodes live in a hash map keyed by
  (root, k); nothing is allocated for nodes the search does not touch.
- The forward side grows from the start; the goals are reached by straight "shots" from an
  expanded node to the nearest nodes of the goal side within `goal_radius`. In the classic,
  unidirectional search the goal side is the goals alone and a valid shot goes on OPEN with
  f = g + shot + 0, so the search ends when it is popped. Bidirectional search also expands
  the goal side (its h is the distance to the start) and stops at the first valid shot
  between the two sides.
- Heuristic: Euclidean distance to the nearest goal (start, backwards). Every edge costs its
  Euclidean length, so h is admissible and consistent. With `weight` w >= 1 the search is weighted
  A* without reopening: unidirectional, the returned cost is <= w * the cheapest path made of
  lattice edges and one shot (w = 1: optimal on that graph; Likhachev et al. 2003). The
  bidirectional search has no such bound (first connection wins); refinement shortens its paths.
- Checks are batched and, with `lazy`, deferred: eager search checks a whole neighbour set
  (nodes, then edges) in one call each; lazy search pushes neighbours unchecked and checks a
  node and its edge only when popped (Lazy Weighted A*, Cohen et al. 2014). Shots from one
  expansion go to one `edges_valid` call. All search checks use the coarse `search_resolution`;
  the path found is re-checked at the problem's resolution and, if it fails, the search runs
  once more checking at that resolution, so a returned path always passes the re-check.
- Moves: "axis" (2 dof unit steps) or "diagonal" (also the 4 C(dof, 2) two-joint diagonals).
- Where the checker is made of sphere models (`SphereChecker`, `AllOf` of them: MBM and the
  episodes), the search runs compiled (`lattice_core`: same nodes, checks and counts, ~2-3x
  faster on MBM box); any other checker gets this module's Python search.
"""

from __future__ import annotations

import dataclasses
import heapq
import itertools
import math
import time
from dataclasses import dataclass

import numpy as np

from picksim.planner.arm import lattice_core as core
from picksim.planner.arm.path import invalid_segments, path_length
from picksim.planner.arm.problem import (
    CountingChecker,
    PlanProblem,
    PlanResult,
    PlanStats,
    Status,
    query_options,
)
from picksim.planner.collision.sphere_checker import packed_models


@dataclass(frozen=True)
class LatticeOptions:
    """Lattice step (rad), move set, heuristic weight, shot radius (None: step * sqrt(dof)),
    shots tried per expansion, coarse check resolution during search (rad), lazy checks and
    bidirectional search. Defaults: `improved-astar`, tuned on the public MBM scenarios."""

    step: float = 0.4
    moves: str = "diagonal"
    weight: float = 3.0
    goal_radius: float | None = 3.0
    shots: int = 2
    search_resolution: float = 1.0 / 64.0
    lazy: bool = True
    bidirectional: bool = True

    def __post_init__(self) -> None:
        if not (self.step > 0 and self.search_resolution > 0 and self.weight >= 1.0):
            raise ValueError("step and search_resolution must be > 0 and weight >= 1")
        if self.moves not in ("axis", "diagonal"):
            raise ValueError(f"moves must be 'axis' or 'diagonal', got {self.moves!r}")
        if self.goal_radius is not None and not self.goal_radius > 0:
            raise ValueError(f"goal_radius must be > 0, got {self.goal_radius}")
        if self.shots < 1:
            raise ValueError(f"shots must be >= 1, got {self.shots}")


CLASSIC = LatticeOptions(moves="axis", weight=1.0, goal_radius=None, shots=1, lazy=False,
                         bidirectional=False)  # fmt: skip
"""The textbook baseline (`astar`): axis moves, optimal A*, eager checks, one direction."""


def move_table(dof: int, moves: str) -> np.ndarray:
    """(M, dof) integer lattice moves: unit axis steps, plus two-joint diagonals if asked."""
    out = [s * np.eye(dof, dtype=np.int64)[i] for i in range(dof) for s in (1, -1)]
    if moves == "diagonal":
        for i, j in itertools.combinations(range(dof), 2):
            for si, sj in itertools.product((1, -1), repeat=2):
                m = np.zeros(dof, dtype=np.int64)
                m[i], m[j] = si, sj
                out.append(m)
    return np.array(out)


class _Lattice:
    """Keys, bounds and checks shared by both sides, with the node validity cache."""

    def __init__(self, checker: CountingChecker, roots: np.ndarray, opts: LatticeOptions):
        self.c, self.opts, self.roots, self.step = checker, opts, roots, opts.step
        lo, hi = np.asarray(checker.lower), np.asarray(checker.upper)
        self.klo = np.ceil((lo - roots) / self.step).astype(np.int64)  # (R, dof)
        self.khi = np.floor((hi - roots) / self.step).astype(np.int64)
        span = self.khi - self.klo + 1
        self.strides = np.hstack([np.ones((len(roots), 1), np.int64), np.cumprod(span, 1)[:, :-1]])
        self.total = int(np.prod(span, axis=1).max())
        self.moves = move_table(checker.dof, opts.moves)
        self.costs = np.linalg.norm(self.moves, axis=1) * self.step
        self.node_ok: dict[int, bool] = {}
        self.table = list(core.new_table())  # the compiled search's node_ok
        self.resolution = opts.search_resolution

    def fits_int64(self) -> bool:
        """The compiled search's keys (key * 2 + side) cannot overflow."""
        return len(self.roots) * self.total < 2**61

    def keys(self, r: int, k: np.ndarray) -> list[int]:
        return ((k - self.klo[r]) @ self.strides[r] + r * self.total).tolist()

    def edges_ok(self, qa: np.ndarray, qb: np.ndarray) -> list[bool]:
        return self.c.edges_valid(qa, qb, self.resolution).tolist()

    def nodes_ok(self, keys: list[int], qs: np.ndarray) -> list[bool]:
        """Node validity, from the cache or from one batched call for the unseen ones."""
        unseen = [i for i, k in enumerate(keys) if k not in self.node_ok]
        if unseen:
            for i, ok in zip(unseen, self.c.valid(qs[unseen]).tolist()):
                self.node_ok[keys[i]] = ok
        return [self.node_ok[k] for k in keys]


class _Side:
    """One direction of the search: OPEN and the closed nodes (created when closed, by id).

    OPEN entries are (f, h, key, parent id, g, move index); a root's entry has parent -1 and
    move -1 - root, a connection waiting on OPEN (unidirectional) has key -1 - its index."""

    def __init__(self, lat: _Lattice, roots: list[int], target: np.ndarray, expand: bool):
        self.lat, self.target = lat, target
        self.ids: dict[int, int] = {}
        self.key, self.root, self.k, self.g, self.parent = [], [], [], [], []
        self.best: dict[int, float] = {}
        self.closed_q = np.empty((64, lat.c.dof))
        self.heap: list[tuple] = []
        zero = np.zeros((1, lat.c.dof), dtype=np.int64)
        for r in roots:
            entry = (0.0, 0.0, lat.keys(r, zero)[0], -1, 0.0, -1 - r)
            if expand:
                self.heap.append(entry)
            else:  # a side that never expands: its roots are its closed set
                self._close(*entry[2:])

    def __len__(self) -> int:
        return len(self.key)

    def _where(self, u: int, move: int) -> tuple[int, np.ndarray]:
        if u < 0:
            return -1 - move, np.zeros(self.lat.c.dof, dtype=np.int64)
        return self.root[u], self.k[u] + self.lat.moves[move]

    def _close(self, key: int, u: int, g: float, move: int) -> int:
        r, k = self._where(u, move)
        v = self.ids[key] = len(self.key)
        self.key.append(key), self.root.append(r), self.k.append(k)
        self.g.append(g), self.parent.append(u)
        if v == len(self.closed_q):
            self.closed_q = np.vstack([self.closed_q, np.empty_like(self.closed_q)])
        self.closed_q[v] = self.lat.roots[r] + self.lat.step * k
        return v

    def expand_one(self) -> int | None:
        """Pop until a node can be closed, push its neighbours and return its id; None if OPEN
        is empty; a connection entry's key (< 0) as soon as one is popped."""
        lat, heap = self.lat, self.heap
        while heap:
            _, _, key, u, gv, move = heapq.heappop(heap)
            if key < 0:
                return key
            if key in self.ids:
                continue
            if lat.opts.lazy and u >= 0:
                if not lat.node_ok.get(key, True):
                    continue  # known to be in collision (pushed before it was found out)
                r, k = self._where(u, move)
                qv = (lat.roots[r] + lat.step * k)[None]
                if key not in lat.node_ok:
                    lat.node_ok[key] = ok = bool(lat.c.valid(qv)[0])
                    if not ok:
                        continue
                if not lat.edges_ok(self.closed_q[u][None], qv)[0]:
                    continue
            v = self._close(key, u, gv, move)
            self._push_neighbours(v)
            return v
        return None

    def _push_neighbours(self, u: int) -> None:
        """Push u's in-bounds, unclosed neighbours. Eager: only those whose node and edge are
        valid (one batched call each) and that improve g. Lazy: all not known to be in
        collision, unchecked, since a cheaper entry may still fail its edge check."""
        lat, r = self.lat, self.root[u]
        moves, keys, qv, g, h = core.neighbours(
            self.k[u], lat.moves, lat.klo[r], lat.khi[r], lat.strides[r], r * lat.total,
            lat.roots[r], lat.step, self.target, lat.costs, self.g[u],
        )  # fmt: skip
        keys, ids, seen = keys.tolist(), self.ids, lat.node_ok
        cand = [j for j, key in enumerate(keys) if key not in ids and seen.get(key, True)]
        if not lat.opts.lazy and cand:
            best = self.best
            cand = [j for j in cand if g[j] < best.get(keys[j], math.inf)]
            ok = lat.nodes_ok([keys[j] for j in cand], qv[cand]) if cand else []
            cand = [j for j, good in zip(cand, ok) if good]
            if cand:
                ok = lat.edges_ok(np.repeat(self.closed_q[u][None], len(cand), 0), qv[cand])
                cand = [j for j, good in zip(cand, ok) if good]
            for j in cand:
                best[keys[j]] = g[j]
        if not cand:
            return
        w, heap = lat.opts.weight, self.heap
        g, h, moves = g.tolist(), h.tolist(), moves.tolist()
        for j in cand:
            heapq.heappush(heap, (g[j] + w * h[j], h[j], keys[j], u, g[j], moves[j]))

    def chain(self, v: int) -> np.ndarray:
        """The configurations from this side's root to v."""
        qs = []
        while v >= 0:
            qs.append(self.closed_q[v])
            v = self.parent[v]
        return np.array(qs[::-1])


class LatticeAStar:
    """`Planner` for the classic (`astar`) and improved (`improved-astar`) lattice A*."""

    def __init__(
        self,
        options: LatticeOptions | None = None,
        name: str = "improved-astar",
        compiled: bool = True,
    ):
        self.options = options or LatticeOptions()
        self.name = name
        self.compiled = compiled  # False: the Python search, whatever the checker

    def _search_compiled(self, lat: _Lattice, packed, max_exp: float, deadline: float):
        """`_search` in one compiled call (`lattice_core.search`): same result, same counts."""
        opts = lat.opts
        radius = opts.goal_radius or lat.step * math.sqrt(lat.c.dof)
        left = np.iinfo(np.int64).max if max_exp == math.inf else int(max_exp)
        code, path, expanded, checked, *lat.table = core.search(
            lat.roots, lat.step, lat.klo, lat.khi, lat.strides, lat.total, lat.moves, lat.costs,
            float(opts.weight), float(radius), int(opts.shots), bool(opts.lazy),
            bool(opts.bidirectional), float(lat.resolution), *packed, left, float(deadline),
            *lat.table,
        )  # fmt: skip
        self._expanded += int(expanded)
        lat.c.count += int(checked)
        status = {core.SOLVED: Status.SOLVED, core.NO_PATH: Status.NO_PATH}
        return status.get(int(code), Status.BUDGET_EXHAUSTED), path if code == core.SOLVED else None

    def plan(self, problem: PlanProblem) -> PlanResult:
        t0 = time.perf_counter()
        dof = problem.checker.dof
        opts, reason = query_options(problem, self.options)
        if reason:
            return PlanResult.failed(Status.BAD_INPUT, reason, dof, planner=self.name)
        checker = CountingChecker(problem.checker)
        # the search trusts its roots (the compiled one checks no edge's endpoints again)
        problem = dataclasses.replace(problem, goals=problem.goals[checker.valid(problem.goals)])
        lat = _Lattice(checker, np.vstack([problem.start, problem.goals]), opts)
        b = problem.budget
        max_exp = math.inf if b.max_expansions is None else b.max_expansions
        max_s = math.inf if b.max_seconds is None else b.max_seconds
        self._expanded = 0

        def out_of_budget() -> bool:
            return self._expanded >= max_exp or time.perf_counter() - t0 >= max_s

        packed = packed_models(problem.checker) if self.compiled else None
        if packed is not None and lat.fits_int64():

            def run() -> tuple[Status, np.ndarray | None]:
                return self._search_compiled(lat, packed, max_exp - self._expanded, t0 + max_s)

        else:

            def run() -> tuple[Status, np.ndarray | None]:
                return self._search(lat, problem, out_of_budget)

        status, path = run()
        res = problem.resolution
        if status is Status.SOLVED and res < lat.resolution:
            if invalid_segments(checker, path, res).any():
                lat.resolution = res  # search again, checking densely from the start
                status, path = run()
        secs = time.perf_counter() - t0
        stats = PlanStats(self._expanded, checker.count, {"search": secs})
        if status is Status.SOLVED:
            stats.lengths["search"] = path_length(path)
            return PlanResult(status, path, "", stats, self.name)
        if status is Status.BUDGET_EXHAUSTED:
            reason = f"budget used up after {self._expanded} expansions and {secs:.3g} s"
        else:
            reason = f"the goal is not reachable on the {opts.step:g} rad lattice"
        return PlanResult.failed(status, reason, dof, stats=stats, planner=self.name)

    def _search(self, lat: _Lattice, problem: PlanProblem, out_of_budget):
        """One run: (status, waypoints from start to goal, or None)."""
        opts, n_goals = lat.opts, len(problem.goals)
        fwd = _Side(lat, [0], problem.goals, expand=True)
        bwd = _Side(lat, list(range(1, n_goals + 1)), problem.start[None], opts.bidirectional)
        sides = (fwd, bwd) if opts.bidirectional else (fwd,)
        links: list[tuple[int, int]] = []  # unidirectional: shots waiting on OPEN
        best = math.inf
        for turn in itertools.count():
            if out_of_budget():
                return Status.BUDGET_EXHAUSTED, None
            side = sides[turn % len(sides)]
            other = bwd if side is fwd else fwd
            u = side.expand_one()
            if u is None:
                return Status.NO_PATH, None
            if u < 0:
                return Status.SOLVED, self._join(fwd, bwd, *links[-1 - u])
            self._expanded += 1
            for v, d in self._shoot(lat, side, u, other, best):
                if opts.bidirectional:
                    a, z = (u, v) if side is fwd else (v, u)
                    return Status.SOLVED, self._join(fwd, bwd, a, z)
                best = min(best, fwd.g[u] + d)
                heapq.heappush(fwd.heap, (fwd.g[u] + d, 0.0, -1 - len(links), -1, 0.0, 0))
                links.append((u, v))
        raise AssertionError("unreachable")

    @staticmethod
    def _shoot(lat: _Lattice, side: _Side, u: int, other: _Side, best: float):
        """Valid shots from u to the `shots` nearest closed nodes of the other side."""
        qu, radius = side.closed_q[u], lat.opts.goal_radius or lat.step * math.sqrt(lat.c.dof)
        near, d = core.nearest(other.closed_q, len(other), qu, radius, best - side.g[u],
                           lat.opts.shots)  # fmt: skip
        if len(near) == 0:
            return []
        ok = lat.edges_ok(np.repeat(qu[None], len(near), 0), other.closed_q[near])
        return [(j, dj) for j, dj, good in zip(near.tolist(), d.tolist(), ok) if good]

    @staticmethod
    def _join(fwd: _Side, bwd: _Side, a: int, z: int):
        """The path start -> a (forward), shot, z -> its goal (backward chain reversed)."""
        return np.vstack([fwd.chain(a), bwd.chain(z)[::-1]])
