"""Occupancy grids in 2D and 3D: world <-> cell transforms, inflation, and rasterising a Scene.

Axis k of `blocked` runs along world axis k (x, y[, z]); cell i covers
[origin + i * resolution, origin + (i + 1) * resolution) and its centre is at + 0.5. A grid built
from a scene is conservative: a cell is blocked if an obstacle may touch it (each cell is tested
as small cubes against the exact signed distance of every primitive whose bounding box reaches
it; a cube is hit when the distance from its centre is below its half diagonal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from picksim.scenes.geometry import aabb, signed_distance
from picksim.scenes.model import Primitive, Scene

BASE_RADIUS = 0.43
"""Radius of the mobile base's footprint (m)."""
BASE_SLAB = (0.05, 1.5)
"""Heights (m) an obstacle must reach into to block the base: above the floor, below the arm."""


@dataclass(frozen=True)
class OccupancyGrid:
    """A boolean grid (True = blocked) placed in the world by `resolution` and `origin`."""

    blocked: np.ndarray
    resolution: float
    origin: tuple[float, ...]

    def __post_init__(self) -> None:
        blocked = np.asarray(self.blocked, dtype=bool)
        if blocked.ndim not in (2, 3) or len(self.origin) != blocked.ndim:
            raise ValueError(f"a {len(self.origin)}D origin for a grid of shape {blocked.shape}")
        if not self.resolution > 0:
            raise ValueError(f"resolution must be > 0, got {self.resolution}")
        object.__setattr__(self, "blocked", blocked)
        object.__setattr__(self, "origin", tuple(float(o) for o in self.origin))

    @property
    def ndim(self) -> int:
        return self.blocked.ndim

    @property
    def shape(self) -> tuple[int, ...]:
        return self.blocked.shape

    def world_to_cell(self, points: np.ndarray) -> np.ndarray:
        """Cells (N, ndim) int64 holding world points (N, ndim); may lie outside the grid."""
        p = np.asarray(points, dtype=float).reshape(-1, self.ndim)
        return np.floor((p - np.asarray(self.origin)) / self.resolution).astype(np.int64)

    def cell_to_world(self, cells: np.ndarray) -> np.ndarray:
        """World centres (N, ndim) of cells (N, ndim)."""
        c = np.asarray(cells, dtype=float).reshape(-1, self.ndim)
        return np.asarray(self.origin) + (c + 0.5) * self.resolution

    def contains(self, cells: np.ndarray) -> np.ndarray:
        """(N,) True where a cell lies inside the grid."""
        c = np.asarray(cells).reshape(-1, self.ndim)
        return np.all((c >= 0) & (c < np.asarray(self.shape)), axis=1)

    def inflate(self, radius: float) -> OccupancyGrid:
        """Also block every cell whose centre is within `radius` of a blocked cell's centre.

        Centre to centre, by Euclidean distance transform (with 1e-9 cell of slack so that a
        radius of exactly k cells includes the k-th cell despite round-off). For a robot that
        must clear every point of an occupied cell, pass radius + resolution * sqrt(ndim) / 2
        (as `floor_grid` does).
        """
        if radius < 0:
            raise ValueError(f"inflation radius must be >= 0, got {radius}")
        if not self.blocked.any():
            return self
        dist = ndimage.distance_transform_edt(~self.blocked, sampling=self.resolution)
        return OccupancyGrid(dist <= radius + 1e-9 * self.resolution, self.resolution, self.origin)


def floor_occupancy(
    scene: Scene, resolution: float = 0.1, slab: tuple[float, float] = BASE_SLAB
) -> OccupancyGrid:
    """2D grid over the scene's floor bounds: cells over which an obstacle or bin enters `slab`.

    Fruit and terrain are not obstacles here (the arm handles fruit; terrain is driven over).
    """
    f = scene.floor
    shape = (_count(f.xmax - f.xmin, resolution), _count(f.ymax - f.ymin, resolution))
    grid = OccupancyGrid(np.zeros(shape, dtype=bool), resolution, (f.xmin, f.ymin))
    obstacles = list(scene.primitives) + [
        Primitive(b.name, "box", tuple(b.half_extents), tuple(b.pos), kind="wall")
        for b in scene.bins
    ]
    blocked = grid.blocked.copy()
    for prim in obstacles:
        lo, hi = aabb(prim)
        z0, z1 = max(lo[2], slab[0]), min(hi[2], slab[1])
        if z0 > z1:
            continue
        cells = _cells_in_box(grid, lo[:2], hi[:2])
        if len(cells) == 0:
            continue
        nz = _count(z1 - z0, resolution)
        dz = (z1 - z0) / nz
        zs = z0 + (np.arange(nz) + 0.5) * dz
        xy = grid.cell_to_world(cells)
        pts = np.column_stack([np.repeat(xy, nz, axis=0), np.tile(zs, len(cells))])
        reach = np.sqrt(2 * (resolution / 2) ** 2 + (dz / 2) ** 2)
        hit = (signed_distance(pts, prim) < reach).reshape(len(cells), nz).any(axis=1)
        blocked[tuple(cells[hit].T)] = True
    return OccupancyGrid(blocked, resolution, grid.origin)


def floor_grid(scene: Scene, resolution: float = 0.1, radius: float = BASE_RADIUS) -> OccupancyGrid:
    """The base's planning grid: `floor_occupancy` inflated so that a footprint of `radius`
    centred on any free cell's centre clears every occupied cell entirely."""
    occupancy = floor_occupancy(scene, resolution)
    return occupancy.inflate(radius + resolution * np.sqrt(2.0) / 2.0)


def voxel_grid(scene: Scene, resolution: float = 0.25, z_max: float | None = None) -> OccupancyGrid:
    """3D grid over the floor bounds from z = 0 (or the lowest terrain) up to `z_max`.

    A voxel is blocked if it reaches below the terrain surface (the highest of the heightfield
    samples around its column, bilinearly interpolated at its corners) or may touch a primitive.
    `z_max` defaults to 1 m above the highest primitive or terrain point.
    """
    f = scene.floor
    tops = [aabb(p)[1][2] for p in scene.primitives]
    heights = np.asarray(scene.terrain.heights, dtype=float) if scene.terrain else np.zeros((1, 1))
    z_min = min(0.0, float(heights.min()))
    if z_max is None:
        z_max = max([0.0, float(heights.max()), *tops]) + 1.0
    shape = tuple(_count(e, resolution) for e in (f.xmax - f.xmin, f.ymax - f.ymin, z_max - z_min))
    grid = OccupancyGrid(np.zeros(shape, dtype=bool), resolution, (f.xmin, f.ymin, z_min))
    blocked = grid.blocked.copy()
    if scene.terrain is not None:
        ground = _terrain_top(scene, grid)
        z_bottom = z_min + np.arange(shape[2]) * resolution
        blocked |= z_bottom[None, None, :] < ground[:, :, None]
    reach = resolution * np.sqrt(3.0) / 2.0
    for prim in scene.primitives:
        lo, hi = aabb(prim)
        cells = _cells_in_box(grid, lo, hi)
        if len(cells):
            hit = signed_distance(grid.cell_to_world(cells), prim) < reach
            blocked[tuple(cells[hit].T)] = True
    return OccupancyGrid(blocked, resolution, grid.origin)


def _count(extent: float, resolution: float) -> int:
    """Cells needed to cover `extent` (at least one); tolerant of float round-off."""
    return max(1, int(np.ceil(extent / resolution - 1e-9)))


def _cells_in_box(grid: OccupancyGrid, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """All cells (N, ndim) of the grid that overlap the world box [lo, hi]."""
    a = np.clip(grid.world_to_cell(lo)[0], 0, np.asarray(grid.shape) - 1)
    b = np.clip(grid.world_to_cell(hi)[0], 0, np.asarray(grid.shape) - 1)
    if np.any(grid.world_to_cell(hi)[0] < 0) or np.any(grid.world_to_cell(lo)[0] >= grid.shape):
        return np.zeros((0, grid.ndim), dtype=np.int64)
    axes = [np.arange(i, j + 1) for i, j in zip(a, b, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, grid.ndim)


def _terrain_top(scene: Scene, grid: OccupancyGrid) -> np.ndarray:
    """(nx, ny) highest terrain height over each column (at its four corners)."""
    t = scene.terrain
    heights = np.asarray(t.heights, dtype=float)  # heights[i][j]: y index i, x index j
    nx, ny = grid.shape[:2]
    xs = grid.origin[0] + np.arange(nx + 1) * grid.resolution
    ys = grid.origin[1] + np.arange(ny + 1) * grid.resolution
    cols = np.clip((xs - t.origin[0]) / t.resolution, 0, heights.shape[1] - 1)
    rows = np.clip((ys - t.origin[1]) / t.resolution, 0, heights.shape[0] - 1)
    corners = ndimage.map_coordinates(
        heights, np.meshgrid(rows, cols, indexing="ij"), order=1, mode="nearest"
    ).T  # (nx + 1, ny + 1)
    return np.maximum.reduce(
        [corners[:-1, :-1], corners[1:, :-1], corners[:-1, 1:], corners[1:, 1:]]
    )
