"""scripts/example_planner.py keeps the planner protocol: solves, passes the dense re-check,
counts its work, and fails honestly (budget exhausted, bad input) where it cannot solve."""

import importlib.util
import sys

import numpy as np
import pytest

from picksim.planner.arm.path import path_valid
from picksim.planner.arm.problem import Budget, CountingChecker, PlanProblem, Status
from tests.planner.box_world import BoxWorld, wall_world, walled_in
from tests.planner.plugin_dist import EXAMPLE

START, GOAL = [-0.5, 0.0], [0.5, 0.0]


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("example_planner_under_test", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop(spec.name, None)


@pytest.mark.parametrize("dof", [2, 3])
def test_solves_around_a_wall_and_passes_the_dense_check(example, dof):
    world = wall_world(dof)
    start, goal = START + [0.2] * (dof - 2), GOAL + [-0.3] * (dof - 2)
    result = example.make_planner().plan(PlanProblem(world, start, goal, seed=3))
    assert result.status is Status.SOLVED, result.reason
    assert np.array_equal(result.waypoints[0], start) and np.array_equal(result.waypoints[-1], goal)
    assert path_valid(world, result.waypoints, 0.005)
    assert (result.waypoints[:, 1] > 0.6).any()  # over the wall, through the top gap
    assert (
        result.stats.expanded > 0
        and result.stats.lengths["shortcut"] <= result.stats.lengths["search"]
    )


def test_a_thin_wall_is_seen_at_the_problems_resolution(example):
    """A 12 mm wall: edges checked at 0.005 rad must not step over it."""
    world = BoxWorld([(0.0, -0.2, 0.006, 0.8)])
    for seed in range(3):
        result = example.make_planner(step=0.8).plan(PlanProblem(world, START, GOAL, seed=seed))
        assert result.solved and path_valid(world, result.waypoints, 0.005)


def test_a_free_line_is_the_answer_and_seeds_repeat(example):
    line = example.make_planner().plan(PlanProblem(BoxWorld([]), START, GOAL))
    assert line.solved and len(line.waypoints) == 2 and line.stats.expanded == 0
    a, b = (example.make_planner().plan(PlanProblem(wall_world(), START, GOAL, seed=5))
            for _ in range(2))  # fmt: skip
    assert np.array_equal(a.waypoints, b.waypoints)


def test_work_is_counted_exactly(example):
    outer = CountingChecker(wall_world())
    result = example.make_planner().plan(PlanProblem(outer, START, GOAL, seed=1))
    # input_reason's one call on start + goal is the only check the planner does not count
    assert result.solved and result.stats.configs_checked == outer.count - 2


def test_an_impossible_query_exhausts_its_budget_and_says_so(example):
    budget = Budget(max_expansions=300, max_seconds=30.0)
    result = example.make_planner().plan(PlanProblem(walled_in(), START, GOAL, budget))
    # a sampler cannot prove there is no path: it never says NO_PATH
    assert result.status is Status.BUDGET_EXHAUSTED and result.waypoints.shape == (0, 2)
    assert result.stats.expanded == 300 and "300 iterations" in result.reason
    assert result.stats.configs_checked > 0


def test_bad_input_is_a_status_not_an_exception(example):
    planner = example.make_planner()
    assert planner.plan(PlanProblem(wall_world(), [0.0, 0.0], GOAL)).status is Status.BAD_INPUT
    odd = planner.plan(PlanProblem(wall_world(), START, GOAL, options={"nope": 1}))
    assert odd.status is Status.BAD_INPUT and "nope" in odd.reason
    assert planner.plan(PlanProblem(wall_world(), START, GOAL, options={"step": 0.2})).solved
