"""Lattice A*: solves, ends exactly, passes the dense re-check, documented statuses and bound."""

import dataclasses

import numpy as np
import pytest

from picksim.planner.arm.lattice_astar import CLASSIC, LatticeAStar, LatticeOptions, move_table
from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import Budget, PlanProblem, Status
from tests.planner.box_world import BoxWorld, wall_world, walled_in

START, GOAL = [-0.5, 0.0], [0.5, 0.0]
VARIANTS = {"classic": CLASSIC, "improved": LatticeOptions(), "uni-lazy": LatticeOptions(
    bidirectional=False), "eager": LatticeOptions(lazy=False)}  # fmt: skip


@pytest.mark.parametrize("name", VARIANTS)
def test_solves_around_a_wall_ending_exactly(name):
    world = wall_world()
    result = LatticeAStar(VARIANTS[name]).plan(PlanProblem(world, START, GOAL))
    assert result.status is Status.SOLVED, result.reason
    w = result.waypoints
    assert np.array_equal(w[0], START) and np.array_equal(w[-1], GOAL)
    assert path_valid(world, w, 0.005)
    assert (w[:, 1] > 0.6).any()  # it went through the gap above the wall
    assert result.stats.expanded > 0 and result.stats.configs_checked > 0
    assert result.stats.lengths["search"] == pytest.approx(path_length(w))


@pytest.mark.parametrize("name", VARIANTS)
def test_walled_in_goal_is_no_path(name):
    result = LatticeAStar(VARIANTS[name]).plan(PlanProblem(walled_in(), START, GOAL))
    assert result.status is Status.NO_PATH and "not reachable" in result.reason
    assert result.waypoints.shape == (0, 2)


@pytest.mark.parametrize(
    "start, goal, reason",
    [
        ([0.0, 0.0], GOAL, "start is in collision"),
        (START, [0.0, -0.5], "goal is in collision"),
        (START, [0.5, 1.5], "goal is outside the joint limits"),
        ([-1.5, 0.0], GOAL, "start is outside the joint limits"),
        (START, [0.5, 0.0, 0.0], "must have 2 joints"),
    ],
)
def test_bad_input_is_a_status_not_an_exception(start, goal, reason):
    result = LatticeAStar().plan(PlanProblem(wall_world(), start, goal))
    assert result.status is Status.BAD_INPUT and reason in result.reason


def test_budget_exhausted_by_expansions_and_by_seconds():
    planner = LatticeAStar(CLASSIC)
    by_count = planner.plan(PlanProblem(wall_world(), START, GOAL, Budget(max_expansions=3)))
    assert by_count.status is Status.BUDGET_EXHAUSTED and by_count.stats.expanded == 3
    by_time = planner.plan(PlanProblem(walled_in(), START, GOAL, Budget(max_seconds=1e-9)))
    assert by_time.status is Status.BUDGET_EXHAUSTED and "budget" in by_time.reason
    bad = planner.plan(PlanProblem(wall_world(), START, GOAL, Budget(max_seconds=-1.0)))
    assert bad.status is Status.BAD_INPUT


def test_weighted_cost_within_its_bound():
    """Unidirectional weighted A* returns at most w times the optimal (w = 1) lattice cost."""
    world = BoxWorld([(0.0, -0.2, 0.05, 0.8), (0.4, 0.4, 0.05, 0.6)])
    base = dataclasses.replace(CLASSIC, step=0.1, moves="diagonal")
    best = LatticeAStar(base).plan(PlanProblem(world, START, GOAL))
    assert best.solved
    for w in (1.5, 3.0):
        result = LatticeAStar(dataclasses.replace(base, weight=w)).plan(
            PlanProblem(world, START, GOAL)
        )
        assert result.solved
        assert path_length(best.waypoints) - 1e-9 <= path_length(result.waypoints)
        assert path_length(result.waypoints) <= w * path_length(best.waypoints) + 1e-9


def test_thin_wall_missed_by_coarse_search_checks_is_caught_by_the_dense_recheck():
    """A 12 mm wall slips between 1/32 rad samples; the re-check sends the search round again."""
    world = BoxWorld([(0.0, -0.2, 0.006, 0.8)])
    coarse = world.edges_valid(np.array([[-0.1, 0.0]]), np.array([[0.3, 0.0]]), 1 / 32)
    assert coarse[0], "the wall must be invisible at the search resolution for this test"
    for opts in (CLASSIC, LatticeOptions()):
        opts = dataclasses.replace(opts, search_resolution=1 / 32)
        result = LatticeAStar(opts).plan(PlanProblem(world, START, GOAL))
        assert result.solved and path_valid(world, result.waypoints, 0.005)
        assert (result.waypoints[:, 1] > 0.6).any()


def test_several_goals_reach_one_of_them_exactly():
    goals = np.array([[0.5, 0.0], [-0.5, -0.7]])
    result = LatticeAStar().plan(PlanProblem(wall_world(), START, goals))
    assert result.solved
    assert any(np.array_equal(result.waypoints[-1], g) for g in goals)
    blocked_first = np.array([[0.0, 0.0], [0.5, 0.0]])  # first goal in collision, second fine
    result = LatticeAStar().plan(PlanProblem(wall_world(), START, blocked_first))
    assert result.solved and np.array_equal(result.waypoints[-1], [0.5, 0.0])


def test_deterministic_and_start_equal_to_goal():
    a = LatticeAStar().plan(PlanProblem(wall_world(3), START + [0.2], GOAL + [-0.3], seed=1))
    b = LatticeAStar().plan(PlanProblem(wall_world(3), START + [0.2], GOAL + [-0.3], seed=1))
    assert a.solved and np.array_equal(a.waypoints, b.waypoints)
    same = LatticeAStar().plan(PlanProblem(wall_world(), START, START))
    assert same.solved and path_length(same.waypoints) == 0.0


def test_options_are_checked():
    assert len(move_table(6, "axis")) == 12 and len(move_table(6, "diagonal")) == 72
    with pytest.raises(ValueError):
        LatticeOptions(step=0.0)
    with pytest.raises(ValueError):
        LatticeOptions(weight=0.5)
    result = LatticeAStar().plan(PlanProblem(wall_world(), START, GOAL, options={"stepp": 1}))
    assert result.status is Status.BAD_INPUT and "stepp" in result.reason
    result = LatticeAStar().plan(PlanProblem(wall_world(), START, GOAL, options={"step": -1}))
    assert result.status is Status.BAD_INPUT
    result = LatticeAStar().plan(PlanProblem(wall_world(), START, GOAL, options={"step": 0.1}))
    assert result.solved
