"""The robot-body pads are measured per robot: the UR5 keeps the pads its sweeps were tuned with,
and every robot's pads cover how far its hulls reach past its spheres."""

import pytest

from picksim.planner.pick.pick_planner import OBSTACLE_MARGIN_M
from picksim.planner.pick.robot_body import hull_pads, mount_links, self_pad
from picksim.robots.robot import load_robot


def test_the_ur5_keeps_its_measured_pads():
    robot = load_robot("ur5")
    assert hull_pads(robot, OBSTACLE_MARGIN_M) == {"upper_arm_link": 0.018, "forearm_link": 0.018}
    assert self_pad(robot) == pytest.approx(0.02)
    assert mount_links(robot) == ("base_link", "shoulder_link")


@pytest.mark.parametrize("name", ("ur3", "ur5", "ur10"))
def test_pads_cover_every_hull_excess(name):
    robot = load_robot(name)
    pads = hull_pads(robot, OBSTACLE_MARGIN_M)
    for link, excess in robot.hull_excess.items():
        assert OBSTACLE_MARGIN_M + pads.get(link, 0.0) >= excess, link
    assert self_pad(robot) >= 0.02
    assert mount_links(robot) == ("base_link", "shoulder_link")
