"""Occupancy grids: transforms, inflation, and the floor and voxel grids built from a Scene."""

from __future__ import annotations

import numpy as np
import pytest

from picksim.planner.grid.astar import plan
from picksim.planner.grid.occupancy import (
    BASE_RADIUS,
    OccupancyGrid,
    floor_grid,
    floor_occupancy,
    voxel_grid,
)
from picksim.scenes import generate
from picksim.scenes.geometry import signed_distance
from picksim.scenes.model import BasePose, Bin, FloorBounds, Heightfield, Primitive, Scene


def scene(*primitives: Primitive, bins=(), terrain=None) -> Scene:
    return Scene("t", "test", 0, (), FloorBounds(0.0, 4.0, 0.0, 3.0), BasePose(0.2, 0.2, 0.0),
                 primitives=primitives, bins=bins, terrain=terrain)  # fmt: skip


def test_world_cell_transforms() -> None:
    grid = OccupancyGrid(np.zeros((8, 6), bool), 0.5, (1.0, -2.0))
    assert grid.world_to_cell([[1.0, -2.0], [1.49, -1.51], [0.99, -2.0]]).tolist() == [
        [0, 0],
        [0, 0],
        [-1, 0],
    ]
    assert grid.cell_to_world([[0, 0], [7, 5]]).tolist() == [[1.25, -1.75], [4.75, 0.75]]
    cells = np.random.default_rng(0).integers(0, 6, (50, 2))
    assert np.array_equal(grid.world_to_cell(grid.cell_to_world(cells)), cells)
    assert grid.contains([[0, 0], [7, 5], [8, 0], [0, -1]]).tolist() == [True, True, False, False]


def test_grid_validation() -> None:
    with pytest.raises(ValueError, match="origin"):
        OccupancyGrid(np.zeros((3, 3), bool), 0.1, (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="resolution"):
        OccupancyGrid(np.zeros((3, 3), bool), 0.0, (0.0, 0.0))
    with pytest.raises(ValueError, match=">= 0"):
        OccupancyGrid(np.zeros((3, 3), bool), 0.1, (0.0, 0.0)).inflate(-1.0)


@pytest.mark.parametrize("shape", [(21, 21), (9, 9, 9)])
def test_inflation_is_centre_to_centre_distance(shape) -> None:
    blocked = np.zeros(shape, bool)
    centre = tuple(n // 2 for n in shape)
    blocked[centre] = True
    grid = OccupancyGrid(blocked, 0.1, (0.0,) * len(shape))
    inflated = grid.inflate(0.3)
    idx = np.indices(shape).reshape(len(shape), -1).T
    expected = np.linalg.norm((idx - centre) * 0.1, axis=1) <= 0.3 + 1e-12
    assert np.array_equal(inflated.blocked.ravel(), expected)
    assert grid.inflate(0.0).blocked.sum() == 1
    empty = OccupancyGrid(np.zeros(shape, bool), 0.1, (0.0,) * len(shape))
    assert not empty.inflate(1.0).blocked.any()


def test_floor_occupancy_uses_the_slab_and_bins() -> None:
    post = Primitive("post", "box", (0.2, 0.2, 0.5), (1.0, 1.0, 0.5), kind="post")
    high = Primitive("sign", "box", (0.3, 0.3, 0.1), (3.0, 2.0, 1.7), kind="wall")
    low = Primitive("slab", "box", (0.3, 0.3, 0.02), (3.0, 1.0, 0.02), kind="ground")
    crate = Bin("bin", (2.0, 2.5, 0.2), (0.15, 0.15, 0.2))
    grid = floor_occupancy(scene(post, high, low, bins=(crate,)), resolution=0.1)
    assert grid.shape == (40, 30) and grid.origin == (0.0, 0.0)
    centres = grid.cell_to_world(np.argwhere(np.ones(grid.shape, bool))).reshape(40, 30, 2)
    under_post = np.all(np.abs(centres - [1.0, 1.0]) < 0.2 + 0.05, axis=-1)
    assert grid.blocked[under_post].all()
    dist = np.linalg.norm(centres - [1.0, 1.0], axis=-1)
    assert not grid.blocked[(dist > 0.5) & (dist < 0.9)].any()
    assert not grid.blocked[np.all(np.abs(centres - [3.0, 1.5]) < 0.8, axis=-1)].any()
    assert grid.blocked[tuple(grid.world_to_cell([2.0, 2.5])[0])]


def test_floor_grid_keeps_the_base_footprint_clear() -> None:
    obstacles = (
        Primitive("trunk", "cylinder", (0.15, 1.0), (1.2, 1.5, 1.0), kind="trunk"),
        Primitive("wall", "box", (0.6, 0.05, 1.0), (2.8, 0.9, 1.0), (0.92388, 0, 0, 0.38268)),
    )
    grid = floor_grid(scene(*obstacles), resolution=0.1)
    cells = np.argwhere(np.ones(grid.shape, bool))
    pts = np.column_stack([grid.cell_to_world(cells), np.full(len(cells), 0.8)])
    clearance = np.min([signed_distance(pts, p) for p in obstacles], axis=0)
    free = ~grid.blocked[tuple(cells.T)]
    assert free.any() and (~free).any()
    assert clearance[free].min() >= BASE_RADIUS  # conservative: every free cell is clear
    assert free[clearance > BASE_RADIUS + 0.1 * np.sqrt(2) + 0.1].all()  # and not by much


def test_voxel_grid_blocks_terrain_and_primitives() -> None:
    terrain = Heightfield((0.0, 0.0), 0.5, tuple((1.0,) * 9 for _ in range(7)))
    ball = Primitive("rock", "sphere", (0.3,), (2.0, 1.5, 2.0), kind="rock")
    grid = voxel_grid(scene(ball, terrain=terrain), resolution=0.25, z_max=3.0)
    assert grid.ndim == 3 and grid.shape == (16, 12, 12) and grid.origin == (0.0, 0.0, 0.0)
    assert grid.blocked[:, :, :4].all() and not grid.blocked[:, :, 4:].all()
    assert grid.blocked[tuple(grid.world_to_cell([2.0, 1.5, 2.0])[0])]
    assert not grid.blocked[tuple(grid.world_to_cell([0.5, 0.5, 2.0])[0])]


def test_scene_grids_are_searchable() -> None:
    s = generate("orchard", 0)
    grid = floor_grid(s)
    start = grid.world_to_cell([s.base_start.x, s.base_start.y])[0]
    free = np.argwhere(~grid.blocked)
    goal = free[np.argmax(np.linalg.norm(free - start, axis=1))]
    assert not grid.blocked[tuple(start)]
    r = plan(grid, tuple(start), tuple(goal))
    assert r.status.value in ("solved", "no_path")
    hills = voxel_grid(generate("mountain", 0), resolution=0.5)
    corner = hills.world_to_cell([1.0, 1.0, 0.25])[0]
    far = hills.world_to_cell([hills.shape[0] * 0.5 - 1.0, hills.shape[1] * 0.5 - 1.0, 0.25])[0]
    assert plan(hills, tuple(corner), tuple(far)).solved
