"""Path helpers: L2 length, max-norm densification, the re-check, repeated waypoints."""

import numpy as np

from picksim.planner.arm.path import (
    densify,
    drop_repeats,
    invalid_segments,
    path_length,
    path_valid,
)
from tests.planner.box_world import wall_world


def test_length_and_densify():
    path = np.array([[0.0, 0.0], [0.3, 0.4], [0.3, 0.4], [0.3, -0.6]])
    assert path_length(path) == 1.5 and path_length(path[:1]) == 0.0
    dense = densify(path, 0.1)
    assert np.array_equal(dense[0], path[0]) and np.array_equal(dense[-1], path[-1])
    assert np.abs(np.diff(dense, axis=0)).max() <= 0.1 + 1e-12
    assert np.isclose(path_length(dense), 1.5)
    assert len(drop_repeats(path)) == 3


def test_recheck_finds_the_segment_through_the_wall():
    world = wall_world()
    path = np.array([[-0.5, 0.0], [-0.5, 0.8], [0.5, 0.8], [0.5, 0.0]])
    assert path_valid(world, path, 0.005)
    through = np.array([[-0.5, 0.0], [0.5, 0.0], [0.5, 0.5]])
    assert not path_valid(world, through, 0.005)
    assert invalid_segments(world, through, 0.005).tolist() == [True, False]
    assert not path_valid(world, np.array([[0.0, 0.0]])) and not path_valid(world, path[:0])
