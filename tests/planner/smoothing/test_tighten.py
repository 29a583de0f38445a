"""Tightening: a taut string around the obstacles, never longer, checked at the dense step."""

import numpy as np
import pytest

from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import CountingChecker, PlanProblem, Status
from picksim.planner.smoothing.tighten import (
    Tightener,
    TightenOptions,
    pull_rounds,
    settle,
    subdivide,
)
from tests.planner.box_world import BoxWorld, wall_world

# over the wall's top (corners at (+-0.05, 0.6)), with slack
DETOUR = np.array([[-0.5, 0.0], [-0.4, 0.8], [-0.1, 0.9], [0.2, 0.9], [0.4, 0.7], [0.5, 0.0]])
TAUT = 2 * np.hypot(0.45, 0.6) + 0.1  # start -> corner -> corner -> goal: 1.6


def finish(world, path, **options):
    problem = PlanProblem(world, path[0], path[-1])
    return Tightener(TightenOptions(**options)).finish(path, problem)


def test_the_detour_becomes_the_taut_string_over_the_wall():
    world = wall_world()
    assert path_valid(world, DETOUR, 0.005)
    result = finish(world, DETOUR, tighten_rounds=100, max_segments=(0.1,))
    w = result.waypoints
    assert result.status is Status.SOLVED
    assert np.array_equal(w[0], DETOUR[0]) and np.array_equal(w[-1], DETOUR[-1])
    assert np.array_equal(subdivide(DETOUR, np.full(5, 3))[::3], DETOUR)  # old vertices exact
    assert path_valid(world, w, 0.005)
    assert TAUT <= path_length(w) < TAUT * 1.01 < path_length(DETOUR) * 0.8
    assert result.stats.lengths["tighten"] == pytest.approx(path_length(w))


def test_every_round_is_no_longer_than_the_one_before():
    checker = CountingChecker(wall_world())
    history = pull_rounds(DETOUR, checker, TightenOptions(tighten_rounds=10))
    lengths = [path_length(h) for h in history]
    assert len(history) > 3 and lengths[0] == pytest.approx(path_length(DETOUR))
    assert all(b <= a + 1e-12 for a, b in zip(lengths, lengths[1:], strict=False))
    assert lengths[-1] < lengths[0] - 0.3


def test_a_wall_too_thin_for_the_screen_is_caught_by_the_dense_check():
    """A 12 mm wall is invisible at a 0.2 rad screen: moves through it are screened in, and the
    dense (0.005) check steps them back."""
    world = BoxWorld([(0.0, -0.2, 0.006, 0.8)])
    assert world.edges_valid(DETOUR[:1], DETOUR[-1:], 0.2)[0]  # the screen sees no wall
    checker = CountingChecker(world)
    history = pull_rounds(DETOUR, checker, TightenOptions(screen_resolution=0.2, tighten_rounds=20))
    assert not path_valid(world, history[-1], 0.005)  # pulled straight through the wall
    out = settle(history, checker, 0.005)
    assert out is not None and path_valid(world, out, 0.005)
    assert (out[:, 1] > 0.6).any() and path_length(out) <= path_length(DETOUR)


def test_an_input_failing_the_dense_check_is_not_vouched_for():
    world = BoxWorld([(0.0, -0.2, 0.006, 0.8)])
    through = np.array([[-0.5, 0.0], [0.5, 0.0]])  # straight through the thin wall
    result = finish(world, through)
    assert not result.solved and "input path fails" in result.reason
    refined = Tightener().refine(through, PlanProblem(world, through[0], through[-1]))
    assert refined.solved and np.array_equal(refined.waypoints, through)  # a Refiner returns it


def test_free_space_and_subdivision():
    result = finish(BoxWorld([]), DETOUR, tighten_rounds=200, max_segments=(0.5,))
    assert path_length(result.waypoints) == pytest.approx(1.0, abs=1e-3)
    pieces = subdivide(DETOUR, np.full(len(DETOUR) - 1, 3))
    assert len(pieces) == 3 * (len(DETOUR) - 1) + 1
    assert path_length(pieces) == pytest.approx(path_length(DETOUR))
    with pytest.raises(ValueError):
        TightenOptions(fractions=(1.5,))
    with pytest.raises(ValueError):
        TightenOptions(max_segments=())


def test_the_repass_after_a_greedy_shortcut_straightens_what_pulling_left():
    """Three rounds of pulling leave the runs between the bends bent; the greedy shortcut over
    the settled vertices straightens them at once, and the second pass is what is kept."""
    world = wall_world()
    once = finish(world, DETOUR, repass_segments=())
    twice = finish(world, DETOUR)
    assert once.solved and twice.solved
    assert path_valid(world, twice.waypoints, 0.005)
    assert path_length(twice.waypoints) < path_length(once.waypoints) - 0.01
    assert path_length(twice.waypoints) >= TAUT - 1e-9
