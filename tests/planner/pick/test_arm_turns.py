"""An arm goal the planner finds no path to is tried again at its placement a joint a turn
round (`Robot.arm_turns`): the tool meets the forearm partway round wrist 2, which cuts that
joint's range in two, and the nearest-home equivalent of a pre-grasp can lie on the side
home cannot reach."""

import dataclasses

import numpy as np

from picksim.planner.arm.problem import PlanProblem
from picksim.planner.budget import Budget, Status
from picksim.planner.pick.pick_planner import ARM_PLAN_EXPANSIONS, PickPlanner
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate

STANCE = (2.41, 0.61, 3.54, 0.67, 0.38, 0.82, -2.11, -4.25, 2.43)
"""Trellis 24300 at sway 0.03 (UR3, nearest-each), tomato_0_7's wide-search stance, rounded."""


def test_a_goal_cut_off_from_home_by_the_tool_is_reached_a_turn_round():
    """With no obstacles at all (trellis 24300's primitives taken away), the UR3 at home has
    no path to this pre-grasp with wrist 2 at -4.25 rad (the equivalent nearest home's -1.57),
    and one to the same placement at 2.03; `arm_path` ends there."""
    robot = load_robot("ur3")
    scene = dataclasses.replace(generate("trellis", 24300), primitives=(), fruit=())
    planner = PickPlanner(robot, scene, "de-astar", 0)
    arm = robot.arm_slice
    stance = np.array(STANCE)
    start = stance.copy()
    start[arm] = robot.home_arm_q
    goal = stance[arm]
    checker = planner.arm_checker(start, [], None)
    direct = planner.arm_planner.plan(
        PlanProblem(checker, start[arm], goal, Budget(2 * ARM_PLAN_EXPANSIONS, 60.0), seed=1)
    )
    assert direct.status is Status.BUDGET_EXHAUSTED  # the side of wrist 2 home cannot reach
    plan = planner.arm_path(start, goal, [], None)
    assert plan.solved, plan.reason
    end = plan.waypoints[-1]
    assert np.allclose(end - goal, [0, 0, 0, 0, 2 * np.pi, 0])
    reached, wanted = start.copy(), stance.copy()
    reached[arm] = end
    assert np.allclose(robot.tcp_pose(reached).homogeneous, robot.tcp_pose(wanted).homogeneous)
    assert np.all(checker.edges_valid(plan.waypoints[:-1], plan.waypoints[1:], 0.01))
