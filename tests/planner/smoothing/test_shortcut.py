"""Shortcutting: shorter, same ends, still valid at the dense resolution, seeded."""

import numpy as np
import pytest

from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import PlanProblem, Status
from picksim.planner.smoothing.shortcut import ShortcutOptions, Shortcutter
from tests.planner.box_world import BoxWorld, wall_world

DETOUR = np.array([[-0.5, 0.0], [-0.4, 0.8], [-0.1, 0.7], [0.2, 0.9], [0.4, 0.7], [0.5, 0.0]])


def refine(world, path, seed=0, **options):
    problem = PlanProblem(world, path[0], path[-1], seed=seed)
    return Shortcutter(ShortcutOptions(**options)).refine(path, problem)


def test_free_space_zigzag_becomes_the_straight_segment():
    zigzag = np.array([[-0.5, 0.0], [-0.2, 0.5], [0.0, -0.5], [0.2, 0.5], [0.5, 0.0]])
    result = refine(BoxWorld([]), zigzag)
    assert result.status is Status.SOLVED
    np.testing.assert_array_equal(result.waypoints, zigzag[[0, -1]])
    assert result.stats.lengths["shortcut"] == pytest.approx(1.0)


@pytest.mark.parametrize("greedy", [True, False])
def test_shorter_valid_and_ends_kept_around_a_wall(greedy):
    world = wall_world()
    assert path_valid(world, DETOUR, 0.005)
    result = refine(world, DETOUR, greedy=greedy, rounds=30)
    w = result.waypoints
    assert np.array_equal(w[0], DETOUR[0]) and np.array_equal(w[-1], DETOUR[-1])
    assert path_length(w) < path_length(DETOUR) - 0.05
    assert path_valid(world, w, 0.005)


def test_a_shortcut_through_a_wall_too_thin_for_the_coarse_check_is_refused():
    """A 12 mm wall is invisible at 0.2 rad; the dense (0.005) check must still refuse it."""
    world = BoxWorld([(0.0, -0.2, 0.006, 0.8)])
    assert world.edges_valid(DETOUR[:1], DETOUR[-1:], 0.2)[0]  # coarse: the straight line "works"
    for seed in range(5):
        result = refine(world, DETOUR, seed=seed, check_resolution=0.2, rounds=30)
        assert path_valid(world, result.waypoints, 0.005)
        assert (result.waypoints[:, 1] > 0.6).any()


def test_same_seed_same_path():
    a = refine(wall_world(), DETOUR, seed=3, greedy=False, rounds=10)
    b = refine(wall_world(), DETOUR, seed=3, greedy=False, rounds=10)
    np.testing.assert_array_equal(a.waypoints, b.waypoints)


def test_two_waypoints_and_bad_options():
    line = DETOUR[[0, 0]]
    np.testing.assert_array_equal(refine(wall_world(), line).waypoints, line)
    with pytest.raises(ValueError):
        ShortcutOptions(batch=0)
