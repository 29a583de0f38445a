"""The stance search's wide fallback: when the usual 40 candidates fail, the oracle's search
(with the hanging fruit as obstacles, from where the robot is) finds the stance, and what it
returns passes the stance search's own tests.

Shelf seed 601 (not a tuning seed), from the start pose, other fruit ignored: the 40 candidates
find stances for 8 of the 13 fruit the oracle can reach; with the fallback, for all 13."""

import numpy as np
import pytest

from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick import stance_search
from picksim.planner.pick.pick_planner import PickPlanner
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
