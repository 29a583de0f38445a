"""The held-fruit setups shared by the recovery and way-back tests: an episode on a small
orchard with the arm reached towards its first fruit, and the checked pull line back."""

import numpy as np

from picksim.robots.arm_description import UR_REACH_Q
from picksim.scenes.generators import generate
from picksim.scenes.model import Primitive
from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
from picksim.sim.world import build_world

REACH_ARM_Q = np.array(UR_REACH_Q)

SCENE = generate("orchard", 0, rows=1, trees_per_row=2)


def tcp_of(robot, q):
    return robot.tcp_pose(q).translation


PULL_BACK_M = 0.09


def reached_with_a_pull_line(robot):
    """An episode on SCENE with the arm at REACH_ARM_Q, its first fruit, q, the cup's axis
    toward where that fruit would be held, and the checked line PULL_BACK_M back along it."""
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert episode.motion.move_arm(REACH_ARM_Q, FruitOutcome("x"), None, "reach") == ""
    q = episode.exec.q()
    fruit = SCENE.fruit[0]
    tcp = tcp_of(robot, q)
    on_axis = episode.planner.held_centers(q[None], episode.planner.held_payload(fruit))[0]
    axis = (on_axis - tcp) / np.linalg.norm(on_axis - tcp)
    line, why = episode.planner.checked_line(q, tcp - axis * PULL_BACK_M, axis,
                                             episode.others(), fruit)  # fmt: skip
    assert line is not None, why
    return episode, fruit, q, axis, line


def held_way_back(robot):
    """`reached_with_a_pull_line`'s episode, fruit, q and line, the fruit's payload, where the
    line takes the held fruit from and to, and the unit directions back along the line and
    level across it."""
    episode, fruit, q, _, line = reached_with_a_pull_line(robot)
    payload = episode.planner.held_payload(fruit)
    start, end = episode.planner.held_centers(line[[0, -1]], payload)
    back = (end - start) / np.linalg.norm(end - start)
    side = np.cross(back, (0.0, 0.0, 1.0))
    return episode, fruit, q, line, payload, (start, end), back, side / np.linalg.norm(side)


def box_at(point, half=0.03, name="surprise") -> Primitive:
    return Primitive(name, "box", (half, half, half), tuple(float(x) for x in point), kind="wall")
