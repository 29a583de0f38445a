"""The fruit in the cup (a payload sphere on the tool) is checked with the arm, at its own
clearance (PAYLOAD_MARGIN_M), and left out when nothing is held."""

import numpy as np
import pinocchio as pin
import pytest

from picksim.planner.pick import drop as drop_module
from picksim.planner.pick.pick_planner import PAYLOAD_MARGIN_M, Payload, PickPlanner
from picksim.robots import parts
from picksim.scenes import generators
from picksim.scenes.model import Fruit

RADIUS = 0.04
HOLD = np.array([0.0, 0.0, 0.165])


@pytest.fixture(scope="module")
def setting(robot):
    scene = generators.generate("orchard", 0)
    planner = PickPlanner(robot, scene, "de-astar", 0)
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    q[robot.arm_slice] = [0.0, -1.2, 1.5, -1.9, -1.57, 0.0]  # reaching forward, cup level
    tool = robot.model.getFrameId("tool")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    pose = data.oMf[tool]
    return planner, q, pose


def _cherry(pose, gap: float) -> Fruit:
    """A 5 mm fruit hanging `gap` beyond the far side of the held one, along the tool axis (a
    world obstacle, so inflated like the others)."""
    at = pose.translation + pose.rotation @ (HOLD + np.array([0.0, 0.0, RADIUS + gap + 0.005]))
    at = tuple(float(x) for x in at)
    return Fruit("cherry", at, 0.005, at, 1.0)


@pytest.mark.parametrize("gap, free_with_fruit", [(0.5 * PAYLOAD_MARGIN_M, False), (0.015, True)])
def test_payload_sphere_keeps_its_clearance(robot, setting, gap, free_with_fruit):
    planner, q, pose = setting
    arm = q[robot.arm_slice][None]
    hanging = [_cherry(pose, gap)]
    bare = planner.arm_checker(q, hanging, None)
    held = planner.arm_checker(q, hanging, None, payload=Payload(tuple(HOLD), RADIUS))
    assert bare.valid(arm)[0]  # the tool alone is far from it
    assert held.valid(arm)[0] == free_with_fruit


SEED_35_AFTER_PULL = np.array(
    [-0.736485, 2.88305, 0.63382, -0.178417, -1.39777, 1.276329, -3.020348, -1.386408, 0.0]
)
"""Orchard seed 35: the robot holding apple_1_0_0 just off its stem, under branch_1_0_1."""


@pytest.fixture(scope="module")
def under_a_branch(robot):
    scene = generators.generate("orchard", 35)
    planner = PickPlanner(robot, scene, "de-astar", 35)
    fruit = next(f for f in scene.fruit if f.name == "apple_1_0_0")
    hanging = [f for f in scene.fruit if f.name != fruit.name]
    payload = Payload((0.0, 0.0, fruit.radius + 0.122), fruit.radius)
    return planner, fruit, hanging, payload


def test_drop_pose_found_under_a_low_branch(robot, under_a_branch, monkeypatch):
    """Both usual drop seeds (over the shoulder, across the drop point) put the upper arm into
    the branch or the fruit's fall; a wider IK seeding finds a free pose, and a reachable one
    (the fruit used to be let go next to the base, which then could not drive away)."""
    planner, fruit, hanging, payload = under_a_branch
    q = SEED_35_AFTER_PULL
    monkeypatch.setattr(drop_module, "DROP_WIDE_SEEDS", 0)
    rng = np.random.default_rng(0)
    assert planner.drop_configuration(q, hanging, fruit, rng, payload) is None
    monkeypatch.undo()
    drop = planner.drop_configuration(q, hanging, fruit, rng, payload)
    assert drop is not None
    assert planner.arm_checker(q, hanging, None, payload=payload).valid(drop[None])[0]
    tcp = robot.tcp_pose(np.r_[q[:3], drop]).translation
    center, half = parts.bin_inner_box()
    c, s = np.cos(q[2]), np.sin(q[2])
    local = np.array([[c, s], [-s, c]]) @ (tcp[:2] - q[:2])
    assert np.all(np.abs(local - np.array(center[:2])) < 1e-3)  # over the bin's middle
    assert planner.arm_path(q, drop, hanging, None, payload).solved


def test_an_excluded_drop_pose_gives_way_to_another_one(robot, under_a_branch):
    """Where the arm planner found no path to a drop pose, the episode asks for another: every
    pose it returns is free and none is within EXCLUDE_RAD of an excluded one."""
    planner, fruit, hanging, payload = under_a_branch
    q = SEED_35_AFTER_PULL
    first = planner.drop_configuration(q, hanging, fruit, np.random.default_rng(0), payload)
    second = planner.drop_configuration(
        q, hanging, fruit, np.random.default_rng(0), payload, exclude=[first]
    )
    assert first is not None and second is not None
    assert np.max(np.abs(second - first)) >= drop_module.EXCLUDE_RAD
    assert planner.arm_checker(q, hanging, None, payload=payload).valid(second[None])[0]
