"""The stance search's wide fallback: when the usual 40 candidates fail, the oracle's search
(with the hanging fruit as obstacles, from where the robot is) finds the stance, and what it
returns passes the stance search's own tests.

Shelf seed 601 (not a tuning seed), from the start pose, other fruit ignored: the 40 candidates
find stances for 8 of the 13 fruit the oracle can reach; with the fallback, for all 13."""

import numpy as np
import pytest

from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick import stance_search
from picksim.planner.pick.pick_planner import RETRY_EFFORT, PickPlanner
from picksim.planner.pick.stance import Stance, StanceFailure
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate

SEED, FRUIT = 601, "orange_1_0_2"


@pytest.fixture(scope="module")
def setup():
    robot = load_robot()
    scene = generate("shelf", SEED)
    fruit = next(f for f in scene.fruit if f.name == FRUIT)
    b = scene.base_start
    return robot, scene, fruit, robot.configuration(b.x, b.y, b.yaw)


def test_the_wide_search_finds_what_the_usual_candidates_miss(setup, monkeypatch):
    robot, scene, fruit, q = setup
    hanging = list(scene.fruit)
    monkeypatch.setattr(stance_search, "WIDE_IK_SOLVES", 0)
    narrow = PickPlanner(robot, scene, "de-astar", SEED).stance(
        fruit, q, hanging, np.random.default_rng(0)
    )
    assert isinstance(narrow, StanceFailure) and narrow.candidates_tried == 40
    monkeypatch.undo()
    planner = PickPlanner(robot, scene, "de-astar", SEED)
    wide = planner.stance(fruit, q, hanging, np.random.default_rng(0))
    assert isinstance(wide, Stance) and wide.candidates_tried > 40
    # the stance passes the tests every stance must: free with the target out of the way,
    # clear of the target too for the way there, a free approach line ending at the fruit
    others = [f for f in hanging if f.name != fruit.name]
    assert planner.whole_body_checker(others, fruit).valid(wide.q_pregrasp[None])[0]
    assert planner.whole_body_checker(hanging, None).valid(wide.q_pregrasp[None])[0]
    assert planner.chassis_clear(wide.q_pregrasp)
    line = wide.approach
    ok = planner.whole_body_checker(others, fruit).edges_valid(
        line[:-1], line[1:], DEFAULT_EDGE_RESOLUTION_RAD
    )
    assert ok.all()
    tip = robot.tcp_pose(line[-1]).translation
    assert np.linalg.norm(tip - wide.contact_point) < 1e-3
    assert np.linalg.norm(tip - np.array(fruit.pos)) < fruit.radius + 0.01


def _stance_from_start(scene_name: str, seed: int, fruit_name: str):
    """`PickPlanner.stance` for one fruit from the scene's start pose, every fruit hanging."""
    robot, scene = load_robot(), generate(scene_name, seed)
    fruit = next(f for f in scene.fruit if f.name == fruit_name)
    b = scene.base_start
    planner = PickPlanner(robot, scene, "de-astar", seed)
    hanging = list(scene.fruit)
    found = planner.stance(fruit, robot.configuration(b.x, b.y, b.yaw), hanging,
                           np.random.default_rng(0))  # fmt: skip
    return robot, planner, hanging, found


def test_a_pre_grasp_is_taken_at_the_turns_the_arm_reaches_from_home():
    """Shelf seed 12600, orange_0_0_1, from the start pose, every fruit hanging: the wide
    search's IK met the pre-grasp with wrist 2 at 4.26 rad (home: -1.57), a placement from
    which the arm planner found no path home (nor did RRT-Connect, nor OMPL in 60 s), and the
    fruit, reachable, was missed. The same placement at -2.02 rad has a path: the stance's
    arm is taken at the 2 pi equivalents nearest home (`Robot.arm_turned_toward`)."""
    robot, planner, hanging, found = _stance_from_start("shelf", 12600, "orange_0_0_1")
    assert isinstance(found, Stance), found
    arm = found.q_pregrasp[robot.arm_slice]
    assert np.all(np.abs(arm - robot.home_arm_q)[robot.turnable] <= np.pi)
    assert planner.pregrasp_path(found.q_pregrasp, hanging).solved


def test_a_pre_grasp_with_no_path_from_home_is_tried_on_its_other_arm_branches():
    """Trellis seed 11202, tomato_0_7, from the start pose, every fruit hanging: the wide
    search's stance has the arm's pan at -0.40 rad, a branch the arm planner finds no path
    from home to (4 x the budget); the same pre-grasp, the base where it is, has other arm
    branches, and one (pan -2.83) has a path: the stance is taken with it."""
    robot, planner, hanging, found = _stance_from_start("trellis", 11202, "tomato_0_7")
    assert isinstance(found, Stance), found
    assert planner.pregrasp_path(found.q_pregrasp, hanging).solved
    tip = robot.tcp_pose(found.approach[-1]).translation
    assert np.linalg.norm(tip - found.contact_point) < 1e-3


def test_the_wide_search_goes_on_past_a_stance_the_arm_cannot_reach_from_home():
    """Shelf seed 19000, orange_0_0_0, from the start pose, every fruit hanging: the first
    stance the wide search found had a pre-grasp that neither de-astar (100000 expansions) nor
    RRT-Connect (200000) joined to home, on any of its 3 other arm branches; the fruit,
    reachable, was given up. The search now goes on past such a stance (WIDE_STANCES_JUDGED),
    and the stance it returns has a path from home on the budget it judges them on (now one
    whose path ends with wrist 2 a turn round from where IK met it: `Robot.arm_turns`)."""
    robot, planner, hanging, found = _stance_from_start("shelf", 19000, "orange_0_0_0")
    assert isinstance(found, Stance), found
    assert planner.pregrasp_path(found.q_pregrasp, hanging, RETRY_EFFORT).solved
