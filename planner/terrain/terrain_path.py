"""Paths over 3D terrain voxel grids: the problem, line of sight, shortcutting, DE refinement, cost.

Paths are (K, 3) float arrays of world points (m), start first. A path is collision-free when
every segment keeps an L-inf clearance of `margin` voxels from every blocked voxel and from the
outside of the grid (`terrain.terrain_ray`: an exact 3D DDA, not sampling); `sampled_free` is an
independent, weaker re-check by dense point sampling.

Overall cost, after the paper's f = w1 * Gamma + w2 * sigma: Gamma is the length in voxels (the
grid's own unit, as the paper's grid maps are) and sigma the sum of turning angles (rad) at the
interior waypoints. Why turning angles rather than squared curvature: a polyline's curvature is
zero on segments and unbounded at vertices, so a discrete squared-curvature sum depends on how
finely the path is sampled; the turning angle at a vertex is the integral of curvature there,
so sigma is the same for a path and any resampling of it (collinear waypoints add 0) and does
not change with the grid's resolution. The weights W1 = 1 (per voxel) and W2 = 5 (voxels per
rad) are ours, the paper gives none: W2 puts w2 * sigma of improved-A* paths at the paper's size
(its cost minus length is about 45-50).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from picksim.planner.arm.path import path_length
from picksim.planner.grid.occupancy import OccupancyGrid, voxel_grid
from picksim.planner.smoothing.de_refine import DEOptions, evolve
from picksim.planner.terrain.terrain_ray import DEFAULT_MARGIN, segments_blocked
from picksim.scenes.model import Scene

W1 = 1.0
"""Weight of the length (per voxel) in the overall cost."""
W2 = 5.0
"""Weight of the turning (voxels per rad) in the overall cost."""


class TerrainProblem(NamedTuple):
    """A voxel grid and the start and goal cells (i, j, k) of a terrain query."""

    grid: OccupancyGrid
    start: tuple[int, int, int]
    goal: tuple[int, int, int]


def ground_cell(grid: OccupancyGrid, i: int, j: int, clearance: float = 0.0) -> tuple[int, ...]:
    """The cell `clearance` metres (rounded to whole voxels) above the lowest free voxel of a
    column; ValueError if the column has no free voxel or that cell is blocked."""
    free = ~grid.blocked[i, j]
    if not free.any():
        raise ValueError(f"column ({i}, {j}) has no free voxel")
    k = int(np.argmax(free)) + int(round(clearance / grid.resolution))
    if k >= grid.shape[2] or grid.blocked[i, j, k]:
        raise ValueError(f"no free voxel {clearance} m above the ground of column ({i}, {j})")
    return (i, j, k)


def terrain_problem(
    scene: Scene, resolution: float = 0.25, clearance: float = 1.0, z_max: float | None = None
) -> TerrainProblem:
    """The paper's terrain query: from the ground at cell (0, 0) to `clearance` metres above the
    ground at the far corner column, on `voxel_grid(scene, resolution, z_max)`."""
    grid = voxel_grid(scene, resolution, z_max)
    nx, ny = grid.shape[:2]
    return TerrainProblem(
        grid, ground_cell(grid, 0, 0), ground_cell(grid, nx - 1, ny - 1, clearance)
    )


def to_voxels(grid: OccupancyGrid, points: np.ndarray) -> np.ndarray:
    """World points (m) -> continuous voxel coordinates (voxel i spans [i, i + 1))."""
    return (np.asarray(points, dtype=float) - np.asarray(grid.origin)) / grid.resolution


def from_voxels(grid: OccupancyGrid, u: np.ndarray) -> np.ndarray:
    """Continuous voxel coordinates -> world points (m)."""
    return np.asarray(grid.origin) + np.asarray(u, dtype=float) * grid.resolution


def _blocked(grid: OccupancyGrid) -> np.ndarray:
    """The grid's blocked array as the compiled kernel takes it."""
    if grid.ndim != 3:
        raise ValueError(f"a terrain grid is 3D, got shape {grid.shape}")
    return np.ascontiguousarray(grid.blocked)


def _check_voxels(
    blocked: np.ndarray, ua: np.ndarray, ub: np.ndarray, margin: float
) -> tuple[np.ndarray, np.ndarray]:
    """(blocked length, hit) of voxel-unit segments ua[n] -> ub[n], any leading shape."""
    ua = np.ascontiguousarray(np.reshape(ua, (-1, 3)), dtype=float)
    ub = np.ascontiguousarray(np.reshape(ub, (-1, 3)), dtype=float)
    return segments_blocked(blocked, ua, ub, float(margin))


def segments_free(
    grid: OccupancyGrid, a: np.ndarray, b: np.ndarray, margin: float = DEFAULT_MARGIN
) -> np.ndarray:
    """(N,) True where the world segment a[n] -> b[n] is collision-free (one compiled call)."""
    _, hit = _check_voxels(_blocked(grid), to_voxels(grid, a), to_voxels(grid, b), margin)
    return ~hit


def segment_free(
    grid: OccupancyGrid, a: np.ndarray, b: np.ndarray, margin: float = DEFAULT_MARGIN
) -> bool:
    """True when the world segment a -> b is collision-free."""
    return bool(segments_free(grid, a, b, margin)[0])


def path_free(grid: OccupancyGrid, path: np.ndarray, margin: float = DEFAULT_MARGIN) -> bool:
    """True when every segment of the path (a single point included) is collision-free."""
    path = np.asarray(path, dtype=float)
    if len(path) == 0:
        return False
    pairs = (path[:-1], path[1:]) if len(path) > 1 else (path, path)
    return bool(segments_free(grid, *pairs, margin).all())


def sampled_free(grid: OccupancyGrid, path: np.ndarray, step: float | None = None) -> bool:
    """Independent re-check: points every `step` m (default a quarter voxel) along the path, and
    its waypoints, all lie in free voxels inside the grid."""
    step = grid.resolution / 4 if step is None else step
    path = np.asarray(path, dtype=float)
    parts = [path[-1:]]
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        parts.append(a + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (b - a))
    cells = grid.world_to_cell(np.vstack(parts))
    inside = grid.contains(cells)
    return bool(inside.all() and not grid.blocked[tuple(cells.T)].any())


def turning_angles(path: np.ndarray) -> np.ndarray:
    """Turning angle (rad) at each interior waypoint; 0 where a neighbouring segment is empty."""
    d = np.diff(np.asarray(path, dtype=float), axis=-2)
    return _turns(d)


def _turns(d: np.ndarray) -> np.ndarray:
    """(..., K-1, 3) segment vectors -> (..., K-2) turning angles."""
    u, v = d[..., :-1, :], d[..., 1:, :]
    nu, nv = np.linalg.norm(u, axis=-1), np.linalg.norm(v, axis=-1)
    ok = (nu > 1e-12) & (nv > 1e-12)
    cos = np.einsum("...i,...i->...", u, v) / np.where(ok, nu * nv, 1.0)
    return np.where(ok, np.arccos(np.clip(cos, -1.0, 1.0)), 0.0)


def path_cost(path: np.ndarray, w1: float = W1, w2: float = W2, unit: float = 1.0) -> float:
    """f = w1 * Gamma + w2 * sigma: Gamma the length in `unit`s (pass the voxel size for voxels),
    sigma the sum of turning angles (rad)."""
    return w1 * path_length(path) / unit + w2 * float(turning_angles(path).sum())


def cells_to_path(grid: OccupancyGrid, cells: np.ndarray) -> np.ndarray:
    """A* cells (K, 3) -> world points at their centres, collinear runs kept."""
    return grid.cell_to_world(np.asarray(cells))


def corner_points(path: np.ndarray) -> np.ndarray:
    """The path's ends and the waypoints where its direction changes (same geometry)."""
    path = np.asarray(path, dtype=float)
    if len(path) < 3:
        return path.copy()
    keep = np.concatenate([[True], turning_angles(path) > 1e-9, [True]])
    return path[keep]


def shortcut_path(
    grid: OccupancyGrid, path: np.ndarray, margin: float = DEFAULT_MARGIN
) -> np.ndarray:
    """Line-of-sight shortcut: from each kept waypoint jump to the farthest later waypoint in
    sight (all candidates of a waypoint in one compiled call). An input segment is kept even if
    blocked, so the result is free whenever the input is."""
    path = np.asarray(path, dtype=float)
    if len(path) < 3:
        return path.copy()
    blocked, u = _blocked(grid), to_voxels(grid, path)
    keep, i, n = [0], 0, len(path)
    while i < n - 1:
        js = np.arange(i + 2, n)
        _, hit = _check_voxels(blocked, np.broadcast_to(u[i], (len(js), 3)), u[js], margin)
        free = js[~hit]
        i = int(free[-1]) if len(free) else i + 1
        keep.append(i)
    return path[keep]


@dataclass(frozen=True)
class TerrainDEOptions:
    """DE over a path's interior waypoints in continuous 3D: population, generations, box
    half-width around each waypoint (voxels), midpoints inserted per segment, cost weights,
    penalty per voxel of blocked length or collision, clearance (voxels), candidates tried."""

    population: int = 24
    generations: int = 150
    spread: float = 4.0
    subdivide: int = 0
    w1: float = W1
    w2: float = W2
    penalty: float = 1e3
    margin: float = DEFAULT_MARGIN
    tries: int = 5
    mutation: tuple[float, float] = (0.5, 1.0)
    recombination: float = 0.7

    def __post_init__(self) -> None:
        if self.population < 5 or self.generations < 1 or self.subdivide < 0 or self.tries < 1:
            raise ValueError("population >= 5, generations >= 1, subdivide >= 0, tries >= 1")
        if not (self.spread > 0 and self.penalty > 0 and 0 < self.margin < 0.5):
            raise ValueError("spread > 0, penalty > 0 and 0 < margin < 0.5 are needed")
        if not (self.w1 > 0 and self.w2 >= 0):
            raise ValueError("w1 > 0 and w2 >= 0 are needed")


class DEOutcome(NamedTuple):
    """The refined path, whether DE's candidate was accepted, and cost evaluations made."""

    path: np.ndarray
    accepted: bool
    evaluations: int


class _Objective:
    """Vectorised DE energy over candidates (S, 3 * (K - 2)) in voxel units: the overall cost,
    plus `penalty` per voxel of blocked length, per colliding segment and per voxel of length
    beyond the input's (so that DE searches among paths no longer than its input)."""

    def __init__(
        self,
        blocked: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        opts: TerrainDEOptions,
        max_length: float,
    ) -> None:
        self.blocked, self.start, self.goal, self.o = blocked, start, goal, opts
        self.max_length = max_length
        self.calls = 0

    def paths(self, x: np.ndarray) -> np.ndarray:
        inner = x.reshape(len(x), -1, 3)
        head = np.broadcast_to(self.start, (len(x), 1, 3))
        tail = np.broadcast_to(self.goal, (len(x), 1, 3))
        return np.concatenate([head, inner, tail], axis=1)

    def parts(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(cost, length, collision measure) of each candidate."""
        p = self.paths(x)
        d = np.diff(p, axis=1)
        length = np.linalg.norm(d, axis=2).sum(axis=1)
        cost = self.o.w1 * length + self.o.w2 * _turns(d).sum(axis=1)
        inside, hit = _check_voxels(self.blocked, p[:, :-1], p[:, 1:], self.o.margin)
        bad = (inside + hit).reshape(len(x), -1).sum(axis=1)
        return cost, length, bad

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.calls += len(x)
        cost, length, bad = self.parts(x)
        return cost + self.o.penalty * (bad + np.maximum(length - self.max_length, 0.0))


def subdivide(path: np.ndarray, pieces: int) -> np.ndarray:
    """Insert `pieces` evenly spaced points into every segment (the geometry is unchanged)."""
    path = np.asarray(path, dtype=float)
    if pieces == 0 or len(path) < 2:
        return path.copy()
    t = np.linspace(0.0, 1.0, pieces + 1, endpoint=False)[None, :, None]
    inner = (path[:-1, None] + t * np.diff(path, axis=0)[:, None]).reshape(-1, 3)
    return np.vstack([inner, path[-1:]])


def de_refine_path(
    grid: OccupancyGrid,
    path: np.ndarray,
    rng: np.random.Generator,
    options: TerrainDEOptions | None = None,
) -> DEOutcome:
    """DE/best/1/bin (`smoothing.de_refine.evolve`) over the interior waypoints of a world path
    (optionally subdivided), ends fixed, each waypoint within `spread` voxels of where it was and
    inside the grid. The result is the best final candidate that is collision-free by the exact
    check, no longer and no costlier than the input; otherwise the input itself (never worse,
    never invalid when the input is valid)."""
    o = options or TerrainDEOptions()
    path = np.asarray(path, dtype=float)
    blocked = _blocked(grid)
    u = to_voxels(grid, subdivide(path, o.subdivide))
    if len(u) < 3:
        return DEOutcome(path.copy(), False, 0)
    base_length = path_length(u)
    base_cost = o.w1 * base_length + o.w2 * float(_turns(np.diff(u, axis=0)).sum())
    objective = _Objective(blocked, u[0], u[-1], o, base_length)
    x0 = u[1:-1].ravel()
    room = np.tile(np.asarray(grid.shape, dtype=float), len(u) - 2)
    lo = np.maximum(x0 - o.spread, o.margin)
    hi = np.minimum(x0 + o.spread, room - o.margin)
    init = np.clip(x0 + rng.normal(0.0, o.spread / 3, (o.population, len(x0))), lo, hi)
    init[0] = x0
    de = DEOptions(population=o.population, generations=o.generations,
                   mutation=o.mutation, recombination=o.recombination)  # fmt: skip
    pop, energy = evolve(objective, init, lo, hi, rng, de)
    cost, length, bad = objective.parts(pop)
    for i in np.argsort(energy, kind="stable")[: o.tries]:
        ok = bad[i] == 0 and length[i] <= base_length + 1e-9 and cost[i] <= base_cost + 1e-9
        if ok and cost[i] < base_cost - 1e-9:
            cand = from_voxels(grid, objective.paths(pop[i][None])[0])
            cand[0], cand[-1] = path[0], path[-1]  # the exact input ends, not a round trip
            if path_free(grid, cand, o.margin):
                return DEOutcome(cand, True, objective.calls)
    return DEOutcome(path.copy(), False, objective.calls)
