"""Terrain paths: exact line of sight, shortcutting, DE refinement (valid, never worse, seeded)."""

from __future__ import annotations

import numpy as np
import pytest

from picksim.planner.grid.astar import plan
from picksim.planner.grid.occupancy import OccupancyGrid
from picksim.planner.terrain.terrain_path import (
    TerrainDEOptions,
    cells_to_path,
    corner_points,
    de_refine_path,
    path_cost,
    path_free,
    path_length,
    segment_free,
    segments_free,
    shortcut_path,
    terrain_problem,
)
from picksim.scenes import generate

RES = 0.5


def wall_grid() -> OccupancyGrid:
    """14 x 10 x 5 voxels of 0.5 m with a wall across x = 7 leaving a gap at the far y end."""
    blocked = np.zeros((14, 10, 5), dtype=bool)
    blocked[7, :8, :] = True
    return OccupancyGrid(blocked, RES, (0.0, 0.0, 0.0))


def dense_free(grid: OccupancyGrid, path: np.ndarray, step: float = 0.01) -> bool:
    """Independent check: points every `step` voxel along the path lie in free voxels."""
    u = (np.asarray(path, float) - np.asarray(grid.origin)) / grid.resolution
    for a, b in zip(u[:-1], u[1:], strict=True):
        n = max(2, int(np.ceil(np.linalg.norm(b - a) / step)) + 1)
        cells = np.floor(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a)).astype(int)
        if np.any(cells < 0) or np.any(cells >= grid.shape):
            return False
        if grid.blocked[tuple(cells.T)].any():
            return False
    return True


def astar_path(grid: OccupancyGrid, start, goal) -> np.ndarray:
    result = plan(grid.blocked, start, goal, "pruned")
    assert result.solved
    return cells_to_path(grid, result.path)


def test_segment_through_a_blocked_voxel_is_blocked_and_clear_ones_are_free():
    grid = wall_grid()
    a, b = grid.cell_to_world([[2, 3, 2], [11, 3, 2]])
    assert not segment_free(grid, a, b)
    c, d = grid.cell_to_world([[2, 9, 2], [11, 9, 2]])
    assert segment_free(grid, c, d)
    # grazing the wall's face (x = 3.5 m) or its top edge counts as touching, hence blocked
    assert not segment_free(grid, [3.5, 0.2, 0.5], [3.5, 3.8, 0.5])
    assert not segment_free(grid, [3.0, 4.0, 0.5], [4.0, 4.0, 0.5])  # grazes the y = 4 m face
    assert segment_free(grid, [3.4, 0.2, 0.5], [3.4, 3.8, 0.5])
    # leaving the grid is a collision
    assert not segment_free(grid, [0.25, 4.75, 1.0], [0.25, 5.5, 1.0])
    ok = segments_free(grid, np.array([a, c]), np.array([b, d]))
    assert ok.tolist() == [False, True]


def test_exact_check_agrees_with_dense_sampling_on_random_segments():
    rng = np.random.default_rng(3)
    grid = OccupancyGrid(rng.random((8, 8, 8)) < 0.08, 1.0, (0.0, 0.0, 0.0))
    a = rng.uniform(0.0, 8.0, (300, 3))
    b = rng.uniform(0.0, 8.0, (300, 3))
    free = segments_free(grid, a, b)
    sampled = np.array([dense_free(grid, np.array([p, q])) for p, q in zip(a, b, strict=True)])
    assert not np.any(free & ~sampled)  # never free where sampling finds a blocked point
    assert free.sum() > 20 and (~free).sum() > 20
    # the exact check finds what sampling finds (up to segments grazing a voxel by < 1e-2)
    assert (sampled & ~free).sum() <= 3


def test_shortcut_of_a_straight_free_line_is_the_line():
    grid = wall_grid()
    path = cells_to_path(grid, [[i, 9, 1] for i in range(1, 13)])
    out = shortcut_path(grid, path)
    np.testing.assert_array_equal(out, path[[0, -1]])
    np.testing.assert_array_equal(corner_points(path), path[[0, -1]])


def test_shortcut_goes_through_the_gap_and_stays_free():
    grid = wall_grid()
    path = astar_path(grid, (1, 1, 1), (12, 1, 1))
    out = shortcut_path(grid, path)
    assert len(out) < len(path)
    assert path_free(grid, out) and dense_free(grid, out)
    assert path_length(out) <= path_length(path)
    np.testing.assert_array_equal(out[[0, -1]], path[[0, -1]])


@pytest.mark.parametrize("shortcut", [True, False])
def test_de_path_is_free_keeps_its_ends_and_is_never_longer_or_costlier(shortcut):
    grid = wall_grid()
    path = astar_path(grid, (1, 1, 1), (12, 1, 3))
    start = shortcut_path(grid, path) if shortcut else corner_points(path)
    opts = TerrainDEOptions(population=12, generations=40)
    out = de_refine_path(grid, start, np.random.default_rng(0), opts)
    assert out.accepted and out.evaluations == 12 * 41
    assert dense_free(grid, out.path) and path_free(grid, out.path)
    np.testing.assert_array_equal(out.path[0], path[0])
    np.testing.assert_array_equal(out.path[-1], path[-1])
    assert path_length(out.path) <= path_length(start) + 1e-12
    assert path_cost(out.path, unit=RES) < path_cost(start, unit=RES)


def test_de_returns_its_input_when_nothing_beats_it():
    grid = wall_grid()
    line = cells_to_path(grid, [[1, 9, 1], [6, 9, 1], [12, 9, 1]])
    out = de_refine_path(grid, line, np.random.default_rng(1), TerrainDEOptions(generations=5))
    assert not out.accepted
    np.testing.assert_array_equal(out.path, line)
    # a wide box lets DE try candidates through the wall: none of them comes back
    bent = cells_to_path(grid, [[4, 3, 1], [7, 9, 1], [10, 3, 1]])
    assert path_free(grid, bent)
    out = de_refine_path(grid, bent, np.random.default_rng(2), TerrainDEOptions(spread=6.0))
    assert path_free(grid, out.path) and dense_free(grid, out.path)
    assert path_length(out.path) <= path_length(bent) + 1e-12


def test_same_seed_same_path():
    grid = wall_grid()
    start = shortcut_path(grid, astar_path(grid, (1, 1, 1), (12, 1, 3)))
    opts = TerrainDEOptions(population=10, generations=20)
    a = de_refine_path(grid, start, np.random.default_rng(7), opts)
    b = de_refine_path(grid, start, np.random.default_rng(7), opts)
    np.testing.assert_array_equal(a.path, b.path)


def test_cost_is_length_in_units_plus_weighted_turning():
    square = np.array([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [2.0, 2.0, 0.0]])
    assert path_cost(square, w1=1.0, w2=3.0, unit=0.5) == pytest.approx(8.0 + 3.0 * np.pi / 2)
    assert path_cost(square[[0, 1]], w1=2.0, w2=3.0) == pytest.approx(4.0)


def test_terrain_problem_on_a_small_mountain():
    scene = generate("mountain", 0, size=6.0, resolution=0.5, hills=2, flat_radius=1.0)
    grid, start, goal = terrain_problem(scene, resolution=0.5, clearance=1.0)
    nx, ny, _ = grid.shape
    assert start[:2] == (0, 0) and goal[:2] == (nx - 1, ny - 1)
    assert not grid.blocked[start] and not grid.blocked[goal]
    assert start[2] == 0 or grid.blocked[0, 0, start[2] - 1]  # on the ground
    ground = int(np.argmax(~grid.blocked[nx - 1, ny - 1]))
    assert goal[2] == ground + 2  # 1 m of clearance in 0.5 m voxels
    path = shortcut_path(grid, astar_path(grid, start, goal))
    out = de_refine_path(grid, path, np.random.default_rng(0), TerrainDEOptions(generations=20))
    assert dense_free(grid, out.path)
