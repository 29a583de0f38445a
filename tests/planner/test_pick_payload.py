"""The fruit in the cup (a payload sphere on the tool) is checked with the arm, at its own
clearance (PAYLOAD_MARGIN_M), and left out when nothing is held."""

import numpy as np
import pinocchio as pin
import pytest

from planner.pick.pick_planner import PAYLOAD_MARGIN_M, Payload, PickPlanner
from scenes import generators
from scenes.model import Fruit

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
