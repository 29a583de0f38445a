"""DE refinement: shortens a valid path, never returns an invalid one, seeded."""

import numpy as np
import pytest

from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import PlanProblem, Status
from picksim.planner.smoothing.de_refine import DEOptions, DERefiner
from tests.planner.box_world import BoxWorld, wall_world

BENT = np.array([[-0.5, 0.0], [-0.3, 0.75], [0.3, 0.75], [0.5, 0.0]])


def refine(world, path, seed=0, **options):
    problem = PlanProblem(world, path[0], path[-1], seed=seed)
    return DERefiner(DEOptions(**options)).refine(path, problem)


class LyingClearance(BoxWorld):
    """Says every configuration is far from everything; `valid` still tells the truth."""

    def clearance(self, qs):
        return np.full(len(np.atleast_2d(qs)), 1.0)


def test_shortens_a_detour_in_free_space_and_keeps_the_ends():
    result = refine(BoxWorld([]), BENT, generations=30, population=16)
    w = result.waypoints
    assert result.status is Status.SOLVED
    assert np.array_equal(w[0], BENT[0]) and np.array_equal(w[-1], BENT[-1])
    assert path_length(w) < path_length(BENT) - 0.2
    assert result.stats.lengths["de"] == pytest.approx(path_length(w))


def test_around_a_wall_stays_valid_at_the_dense_resolution():
    world = wall_world()
    assert path_valid(world, BENT, 0.005)
    result = refine(world, BENT, generations=20, population=16)
    assert path_valid(world, result.waypoints, 0.005)
    assert path_length(result.waypoints) <= path_length(BENT)


def test_candidates_failing_the_dense_check_are_rejected():
    """With a lying clearance DE 'cuts' through the wall; the re-check must refuse all of it."""
    world = LyingClearance([(0.0, -0.2, 0.05, 0.8)])
    result = refine(world, BENT, generations=20, population=16, spread=0.8, tries=3)
    assert path_valid(world, result.waypoints, 0.005)


def test_same_seed_same_path_and_a_straight_path_is_left_alone():
    a = refine(wall_world(), BENT, seed=4)
    b = refine(wall_world(), BENT, seed=4)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    line = BENT[[0, -1]]
    np.testing.assert_array_equal(refine(wall_world(), line).waypoints, line)


def test_options_are_checked():
    with pytest.raises(ValueError):
        DEOptions(population=2)
    with pytest.raises(ValueError):
        DEOptions(spread=0.0)
