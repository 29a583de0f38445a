"""Base paths on the floor grid: improved A* (jump-point pruned, optimal), then line-of-sight
shortcutting, with the yaw turned smoothly along the way; every segment re-checked against the
whole-body sphere model (arm folded) so the grid's conservatism is not the only guarantee.

The grid blocks cells where the footprint disc (radius = half-diagonal of the chassis) could
touch an obstacle. A stance chosen by whole-body IK may stand closer to a tree than that disc
allows (the chassis is a box, not a disc); the start and goal are therefore connected to the
nearest free cell by a straight segment that the exact checker must accept.
"""

from __future__ import annotations

import functools
import time

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

from picksim.planner.arm.path import path_length
from picksim.planner.arm.problem import PlanResult, PlanStats
from picksim.planner.budget import Status
from picksim.planner.collision.bounded_cache import BoundedCache
from picksim.planner.collision.validity import ValidityChecker
from picksim.planner.grid.astar import plan as grid_plan
from picksim.planner.grid.occupancy import OccupancyGrid, floor_grid
from picksim.robots import parts
from picksim.scenes.model import Scene

GRID_RESOLUTION_M = 0.05
FOOTPRINT_MARGIN_M = 0.05
EDGE_RESOLUTION = 0.01
"""Max-norm sampling step (m or rad) when re-checking base segments with the sphere model."""
ESCAPE_RADIUS_M = 0.6
FALLEN_Z_M = 0.1
"""A fruit whose bottom is below this height lies on the floor."""
CONNECT_TRIES = 64
"""Free cells tried at once (nearest first) when connecting a pose to the grid, in at most
CONNECT_BATCHES batches, out to CONNECT_RADIUS_M: a stance between a tree and a fruit that fell
beside the base (its disc is grown by the footprint) had no free cell within 0.6 m reachable
in a straight line, the 39th nearest within 1.5 m was (orchard seed 7113: every stance after
that failed, 7 fruit unpicked)."""
CONNECT_BATCHES = 4
CONNECT_RADIUS_M = 1.5
START_CACHE = 8
SAME_POSE = 1e-3
"""(m, rad) A goal this close to the base's pose is where the base is: no drive."""
BASE_REPLANS = 3
"""Grid searches again, with the cells of a segment the whole body collides on blocked."""


@functools.cache
def _offsets_nearest_first(r: int) -> np.ndarray:
    """Grid offsets (i, j) with |i|, |j| <= r, nearest first (ties in a fixed order)."""
    i, j = np.meshgrid(np.arange(-r, r + 1), np.arange(-r, r + 1), indexing="ij")
    offsets = np.column_stack([i.ravel(), j.ravel()])
    return offsets[np.argsort(np.hypot(offsets[:, 0], offsets[:, 1]), kind="stable")]


class BasePlanner:
    def __init__(self, scene: Scene, home_arm_q: np.ndarray, variant: str = "pruned") -> None:
        """`home_arm_q`: the folded arm pose the base drives with (the robot's)."""
        self.scene = scene
        self.home_arm_q = np.asarray(home_arm_q, dtype=float)
        self.variant = variant
        radius = parts.footprint_radius() + FOOTPRINT_MARGIN_M
        self.grid: OccupancyGrid = floor_grid(scene, GRID_RESOLUTION_M, radius)
        self._graph_cache: sparse.csr_matrix | None = None
        self._starts: BoundedCache[tuple[OccupancyGrid, np.ndarray | None]] = BoundedCache(
            START_CACHE
        )
        """(checker, base pose) -> the grid for that checker and the start's connected cell:
        a stance search plans from one start to hundreds of goals (each drive check)."""

    def distance_field(self, xy: np.ndarray):
        """Driving distance (m) over the free floor from xy to any point: a function of (N, 2)
        points (inf where unreachable), from one Dijkstra over the 8-connected grid."""
        blocked = self.grid.blocked
        cell = self._nearest_free_cell(np.asarray(xy, float))
        if cell is None:
            return lambda pts: np.full(len(np.atleast_2d(pts)), np.inf)
        graph = self._graph()
        dist = dijkstra(graph, indices=int(np.ravel_multi_index(tuple(cell), blocked.shape)))
        dist = dist.reshape(blocked.shape) * self.grid.resolution

        def lookup(pts: np.ndarray) -> np.ndarray:
            pts = np.atleast_2d(pts)
            out = np.full(len(pts), np.inf)
            for k, p in enumerate(pts):
                c = self._nearest_free_cell(p)
                if c is not None:
                    out[k] = dist[tuple(c)] + float(
                        np.linalg.norm(self.grid.cell_to_world(c[None])[0] - p)
                    )
            return out

        return lookup

    def _graph(self) -> sparse.csr_matrix:
        """The free cells as an 8-connected graph (diagonal sqrt 2, no corner cutting)."""
        if self._graph_cache is not None:
            return self._graph_cache
        free = ~self.grid.blocked
        nx, ny = free.shape
        idx = np.arange(nx * ny).reshape(nx, ny)
        rows, cols, weights = [], [], []
        for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
            i = np.arange(nx - dx)[:, None]
            j = np.arange(max(0, -dy), ny - max(0, dy))[None, :]
            ok = free[i, j] & free[i + dx, j + dy]
            if dx and dy:
                ok &= free[i + dx, j] & free[i, j + dy]
            src, dst = np.broadcast_to(idx[i, j], ok.shape)[ok], idx[i + dx, j + dy][ok]
            rows += [src, dst]
            cols += [dst, src]
            weights += [np.full(len(src), np.hypot(dx, dy))] * 2
        self._graph_cache = sparse.csr_matrix(
            (np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
            shape=(nx * ny, nx * ny),
        )
        return self._graph_cache

    def _free(self, xy: np.ndarray) -> np.ndarray:
        cells = self.grid.world_to_cell(np.atleast_2d(xy))
        inside = self.grid.contains(cells)
        free = np.zeros(len(cells), dtype=bool)
        free[inside] = ~self.grid.blocked[tuple(cells[inside].T)]
        return free

    def base_ok(self, xy: np.ndarray) -> bool:
        """The base may stand at xy: inside the floor bounds (the exact checker judges contact)."""
        f = self.scene.floor
        x, y = float(xy[0]), float(xy[1])
        return f.xmin <= x <= f.xmax and f.ymin <= y <= f.ymax

    def _free_cells_near(self, xy: np.ndarray, grid: OccupancyGrid,
                         radius: float = ESCAPE_RADIUS_M) -> np.ndarray:  # fmt: skip
        """Free cells of `grid` within `radius` of xy, nearest first."""
        cell = grid.world_to_cell(xy[None])[0]
        cand = cell + _offsets_nearest_first(int(np.ceil(radius / grid.resolution)))
        cand = cand[grid.contains(cand)]
        return cand[~grid.blocked[tuple(cand.T)]]

    def _start(self, q: np.ndarray, checker: ValidityChecker, escape, round_fallen: bool):
        """The grid for `checker` (`round_fallen`: with the fruit lying on the floor blocked)
        and the cell q's base connects to (cached, see _starts)."""
        key = (checker, tuple(np.round(np.asarray(q[:3], float), 9)), round_fallen)

        def build() -> tuple[OccupancyGrid, np.ndarray | None]:
            grid = self._grid_for(checker) if round_fallen else self.grid
            cell = self._connect(q, np.asarray(q[:2], float), float(q[2]), checker, grid, escape)
            return grid, cell

        return self._starts.get(key, build)

    def _grid_for(self, checker: ValidityChecker) -> OccupancyGrid:
        """The floor grid with the fruit lying on the floor (fallen after a failed pick) blocked
        too, as discs grown like the trees' cells: the search goes round them instead of the
        exact check refusing every path that passes one. (Fruit still hanging low are left to
        the exact check: they hang under the canopy, where stances stand close.)"""
        low = [(np.array(f.pos[:2]), f.radius) for f in _fallen(checker)]
        if not low:
            return self.grid
        g = self.grid
        centres = g.cell_to_world(np.argwhere(np.ones(g.shape, dtype=bool))).reshape(*g.shape, 2)
        grow = parts.footprint_radius() + FOOTPRINT_MARGIN_M + g.resolution * np.sqrt(2.0) / 2.0
        blocked = g.blocked.copy()
        for xy, r in low:
            blocked |= np.linalg.norm(centres - xy, axis=-1) < grow + r
        return OccupancyGrid(blocked, g.resolution, g.origin)

    def _connect(self, q, xy, yaw, checker, grid, edges=None) -> np.ndarray | None:
        """The nearest free cell of `grid` (of the first CONNECT_TRIES) that a straight move
        from xy at fixed yaw reaches collision-free under the sphere model
        (`edges(a, b, resolution)` judges the moves instead when given)."""
        edges = edges or checker.edges_valid
        free = self._free_cells_near(xy, grid, CONNECT_RADIUS_M)[: CONNECT_TRIES * CONNECT_BATCHES]
        for at in range(0, len(free), CONNECT_TRIES):
            cells = free[at : at + CONNECT_TRIES]
            seg = np.tile(np.asarray(q, float), (2 * len(cells), 1))
            seg[:, 3:] = self.home_arm_q
            seg[:, 2] = yaw
            seg[0::2, :2] = xy
            seg[1::2, :2] = grid.cell_to_world(cells)
            ok = edges(seg[0::2], seg[1::2], EDGE_RESOLUTION)
            if ok.any():
                return cells[int(np.argmax(ok))]
        return None

    def _nearest_free_cell(self, xy: np.ndarray) -> np.ndarray | None:
        free = self._free_cells_near(xy, self.grid)
        return free[0] if len(free) else None

    def _configs(self, q: np.ndarray, xy: np.ndarray, yaw0: float, yaw1: float) -> np.ndarray:
        """Whole-body configurations along a base polyline, arm at home. The yaw is held on the
        first and last segments (leaving and entering a stance next to a tree) and blended by
        arc length in between."""
        dyaw = (yaw1 - yaw0 + np.pi) % (2 * np.pi) - np.pi
        if abs(yaw0 + dyaw) > 2 * np.pi - 0.1:  # stay inside the yaw joint's +-2 pi
            dyaw -= np.sign(yaw0 + dyaw) * 2 * np.pi
        out = np.tile(np.asarray(q, dtype=float), (len(xy), 1))
        out[:, :2] = xy
        out[:, 3:] = self.home_arm_q
        if len(xy) <= 2:
            out[:, 2] = yaw0 + np.linspace(0.0, 1.0, len(xy)) * dyaw
            return out
        inner = xy[1:-1]
        s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(inner, axis=0), axis=1))])
        frac = s / s[-1] if s[-1] > 0 else np.linspace(0.0, 1.0, len(inner))
        out[0, 2] = yaw0
        out[1:-1, 2] = yaw0 + frac * dyaw
        out[-1, 2] = yaw0 + dyaw
        return out

    def _shortcut(self, q, xy, yaw0, yaw1, checker) -> np.ndarray:
        """Greedy line of sight over the whole polyline, the start and the goal included: from
        each kept point, jump to the farthest point reachable by a straight segment (the yaw
        blended linearly along it) that the whole-body checker accepts. Returns the
        configurations (K, nq) at the kept points, with the yaw each was checked at: what is
        driven is what was checked. The escape segments out of and into the stances (yaw
        held, `_configs`) are kept only where no straight move replaces them: every corner
        left is one where the base slows down (orchard seed 9542, the 16 drives between its
        plan's stances: 64.0 s timed with them kept always, 52.3 s shortcut; a 9 cm move
        took 2.1 s as three segments, 0.6 s as one)."""
        full = self._configs(q, xy, yaw0, yaw1)
        kept, i = [0], 0
        while i < len(full) - 1:
            j = len(full) - 1
            while j > i + 1:
                if checker.edges_valid(full[i : i + 1], full[j : j + 1], EDGE_RESOLUTION)[0]:
                    break
                j -= 1
            kept.append(j)
            i = j
        return full[kept]

    def _escape(self, q: np.ndarray, checker: ValidityChecker):
        """How to judge the first move when the base starts inside its footprint margin (a
        fruit fell against the chassis): the checker's `escape_valid` (move away, never
        closer), or None when the start is valid (or the checker has no such rule)."""
        start = np.asarray(q, dtype=float).copy()
        start[3:] = self.home_arm_q
        if not hasattr(checker, "escape_valid") or checker.valid(start[None])[0]:
            return None
        return checker.escape_valid

    def plan(self, q: np.ndarray, goal: np.ndarray, checker: ValidityChecker) -> PlanResult:
        """Base waypoints (K, 3) of (x, y, yaw) from q's base to `goal`, arm at home: on the
        grid with the fruit lying on the floor blocked (`_grid_for`), else on the grid without
        them, the exact check judging the way past them. The discs round a fallen fruit are
        the footprint's circle, wider than the chassis box, and can wall the base in (orchard
        seed 10717 at sway 0.04: a fruit let go rolled to 0.57 m of the base, between two
        trees, and every drive from there failed "the goal is not reachable from the start":
        7 fruit called unreachable)."""
        res = self._plan(q, goal, checker, True)
        if not res.solved and _fallen(checker):
            past = self._plan(q, goal, checker, False)
            if past.solved:
                return past
        return res

    def _plan(self, q: np.ndarray, goal: np.ndarray, checker: ValidityChecker,
              round_fallen: bool) -> PlanResult:  # fmt: skip
        t0 = time.perf_counter()
        stats = PlanStats()
        if np.max(np.abs(np.asarray(goal[:3], float) - np.asarray(q[:3], float))) < SAME_POSE:
            here = np.asarray(q[:3], float)[None]  # the base is there: nothing to plan
            return PlanResult(Status.SOLVED, here, "", stats, planner=f"base-{self.variant}")
        start_xy, goal_xy = np.asarray(q[:2], float), np.asarray(goal[:2], float)
        dyaw = self._configs(q, np.zeros((2, 2)), q[2], goal[2])[-1, 2]
        escape = self._escape(q, checker)
        grid, s_cell = self._start(q, checker, escape, round_fallen)
        g_cell = self._connect(q, goal_xy, float(dyaw), checker, grid)
        if s_cell is None or g_cell is None:
            which = "start" if s_cell is None else "goal"
            return PlanResult.failed(
                Status.NO_PATH, f"no free floor reachable in a straight line from the {which}", 3
            )
        for attempt in range(BASE_REPLANS + 1):
            res = grid_plan(grid, tuple(s_cell), tuple(g_cell), self.variant)
            stats.expanded += res.expanded
            stats.seconds["search"] = stats.seconds.get("search", 0.0) + res.seconds
            if not res.solved:
                reason = f"floor grid: {res.reason or res.status.value}"
                return PlanResult.failed(res.status, reason, 3, stats=stats)
            cells_xy = grid.cell_to_world(res.path)
            xy = np.vstack([start_xy, cells_xy, goal_xy])
            t1 = time.perf_counter()
            full = self._shortcut(q, xy, float(q[2]), float(goal[2]), checker)
            stats.seconds["shortcut"] = (
                stats.seconds.get("shortcut", 0.0) + time.perf_counter() - t1
            )
            ok = checker.edges_valid(full[:-1], full[1:], EDGE_RESOLUTION)
            if escape is not None:
                ok[0] = escape(full[:1], full[1:2], EDGE_RESOLUTION)[0]
            if np.all(ok):
                break
            k = int(np.argmin(ok))
            if attempt == BASE_REPLANS or k in (0, len(ok) - 1):
                where = f"segment {k + 1}/{len(ok)} from ({full[k, 0]:.2f}, {full[k, 1]:.2f})"
                return PlanResult.failed(
                    Status.NO_PATH,
                    f"base path collides under the sphere model: {where}",
                    3,
                    stats=stats,
                )
            # A grid step the disc allowed but the whole body does not (the folded arm under
            # a low branch): block the cells it crosses and search again.
            grid = _blocked_along(
                grid, full[k, :2], full[k + 1, :2], {tuple(s_cell), tuple(g_cell)}
            )
        xy = full[:, :2]
        stats.lengths["search"] = path_length(np.vstack([start_xy, cells_xy, goal_xy]))
        stats.lengths["shortcut"] = path_length(xy)
        stats.seconds["check"] = time.perf_counter() - t0 - sum(stats.seconds.values())
        return PlanResult(Status.SOLVED, full[:, :3], "", stats, planner=f"base-{self.variant}")


def _fallen(checker: ValidityChecker) -> list:
    """The fruit lying on the floor among the checker's footprint's low fruit."""
    low = getattr(getattr(checker, "footprint", None), "low_fruit", ())
    return [f for f in low if f.pos[2] - f.radius < FALLEN_Z_M]


def _blocked_along(grid: OccupancyGrid, a: np.ndarray, b: np.ndarray, keep: set) -> OccupancyGrid:
    """`grid` with the cells of the segment a-b blocked, except those in `keep` (the search's
    start and goal cells)."""
    n = max(2, int(np.ceil(np.linalg.norm(b - a) / (grid.resolution / 2))) + 1)
    pts = a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)
    cells = grid.world_to_cell(pts)
    blocked = grid.blocked.copy()
    for c in cells[grid.contains(cells)]:
        if tuple(c) not in keep:
            blocked[tuple(c)] = True
    return OccupancyGrid(blocked, grid.resolution, grid.origin)
