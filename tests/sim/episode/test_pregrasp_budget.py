"""The episode plans the arm's way from home to a stance's pre-grasp on the budget the stance's
test may have found it on: a wide stance's path from home is asked for on RETRY_EFFORT."""

import numpy as np

from picksim.planner.arm.problem import PlanResult
from picksim.planner.budget import Status
from picksim.planner.pick.pick_planner import RETRY_EFFORT
from picksim.planner.pick.stance import Stance
from picksim.robots.robot import load_robot
from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
from picksim.sim.world import build_world
from tests.sim.episode.held_fruit import REACH_ARM_Q, SCENE


def test_a_pre_grasp_with_no_path_on_the_usual_budget_is_planned_again_on_the_retry_budget(
    monkeypatch,
):
    """With the arm at home and a pre-grasp its planner joins to home only on RETRY_EFFORT
    (as the wide search's test asks: shelf 19000's orange_0_0_0 had such a stance), the
    episode reaches the pre-grasp; before, "pregrasp: arm planning failed" and the fruit was
    missed. Here the usual budget is made to fail."""
    robot = load_robot()
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert episode._at_home()
    q = episode.exec.q()
    goal = q.copy()
    goal[robot.arm_slice] = REACH_ARM_Q
    stance = Stance(goal, np.vstack([goal, goal]), np.array([1.0, 0, 0]), np.zeros(3), 0.0, 0)
    real, efforts = episode.planner.arm_path, []

    def only_on_the_retry_budget(q, arm_goal, hanging, target, payload=None, effort=1):
        efforts.append(effort)
        if effort < RETRY_EFFORT:
            return PlanResult.failed(Status.BUDGET_EXHAUSTED, "made to fail", 6)
        return real(q, arm_goal, hanging, target, payload, effort)

    monkeypatch.setattr(episode.planner, "arm_path", only_on_the_retry_budget)
    assert episode._to_pregrasp(stance, FruitOutcome("x")) == ""
    assert efforts == [1, RETRY_EFFORT]
    arm = episode.exec.q()[robot.arm_slice]
    assert np.max(np.abs(arm - episode.motion.turned(REACH_ARM_Q))) < 0.05
