"""Checked = executed, and failures that do not end the episode.

- the arm near the fruit is commanded along the very joint path that was checked;
- a line through an obstacle is refused before the arm moves;
- an unexpected MuJoCo contact stops the motion at once and the arm backs out the way it came;
- a start the planner finds in collision is escaped by retracing, not given up on;

The way back with the fruit in the cup is test_way_back.py.
"""

import dataclasses

import mujoco
import numpy as np

from picksim.planner.pick.pick_planner import Payload, PickPlanner
from picksim.sim.episode.approach import (
    RETARGET_RAD_PER_S,
    SETTLE_S,
    follow_path,
)
from picksim.sim.episode.executor import SETTLED_RAD
from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
from picksim.sim.world import build_world
from tests.sim.episode.held_fruit import (
    REACH_ARM_Q,
    SCENE,
    box_at,
    tcp_of,
)


def _reach_goal(episode) -> np.ndarray:
    """REACH_ARM_Q, checked free in the episode's own planning model."""
    q = episode.exec.q()
    q[episode.robot.arm_slice] = REACH_ARM_Q
    checker = episode.planner.arm_checker(q, episode.others(), None)
    assert checker.valid(REACH_ARM_Q[None])[0]
    return q


def _distance_to_polyline(q: np.ndarray, path: np.ndarray) -> float:
    a, b = path[:-1], path[1:]
    d = b - a
    t = np.clip(
        np.einsum("ij,ij->i", q - a, d) / np.maximum(np.einsum("ij,ij->i", d, d), 1e-30), 0, 1
    )
    return float(np.min(np.linalg.norm(a + t[:, None] * d - q, axis=1)))


def test_a_line_is_executed_along_the_checked_joint_path(robot):
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    out = FruitOutcome("line")
    assert episode.motion.move_arm(REACH_ARM_Q, out, None, "reach") == ""
    q = episode.exec.q()
    tcp = tcp_of(robot, q)
    axis = robot.tcp_pose(q).rotation[:, 2]
    line, why = episode.planner.checked_line(q, tcp + 0.08 * axis, axis, episode.others(), None)
    assert line is not None, why
    res = follow_path(episode.exec, line, 1.0)
    assert res.completed
    arm = episode.robot.arm_slice
    worst = max(_distance_to_polyline(s, line[:, arm]) for s in res.executed)
    assert worst < 1e-9  # every commanded sample lies on the checked segments
    assert np.linalg.norm(tcp_of(robot, episode.exec.q()) - (tcp + 0.08 * axis)) < 0.005
    # it ends once the servos have caught up (SETTLED_RAD), not after a fixed SETTLE_S
    assert np.max(np.abs(episode.exec.q()[arm] - line[-1, arm])) < SETTLED_RAD
    assert 1.0 < res.duration_s < 1.0 + SETTLE_S


def test_a_path_switched_to_near_the_end_of_a_motion_is_not_rushed(robot):
    """Re-aiming at a swaying fruit switches to a new checked path, followed over the time
    left, but never faster than RETARGET_RAD_PER_S on average: one taken 40 ms before the end
    was run in those 40 ms and left the tracking tube (orchard seed 10703, sway 0.04)."""
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert episode.motion.move_arm(REACH_ARM_Q, FruitOutcome("x"), None, "reach") == ""
    q = episode.exec.q()
    tcp, axis = tcp_of(robot, q), robot.tcp_pose(q).rotation[:, 2]
    side = np.cross(axis, (0.0, 0.0, 1.0))
    side /= np.linalg.norm(side)
    line, why = episode.planner.checked_line(q, tcp + 0.03 * axis, axis, episode.others(), None)
    assert line is not None, why
    switched = []

    def retarget(q_cmd):
        if switched or float(episode.data.time) - t0 < 0.35:  # once, 50 ms before the end
            return None
        new, why = episode.planner.checked_line(q_cmd, tcp + 0.03 * axis + 0.03 * side, axis,
                                                episode.others(), None)  # fmt: skip
        assert new is not None, why
        switched.append((float(episode.data.time), new))
        return new

    t0 = float(episode.data.time)
    res = follow_path(episode.exec, line, 0.4, retarget=retarget, settle_s=0.0)
    assert res.completed and switched
    at, new = switched[0]
    arm = episode.robot.arm_slice
    length = float(np.abs(np.diff(new[:, arm], axis=0)).max(axis=1).sum())
    assert t0 + res.duration_s - at >= length / RETARGET_RAD_PER_S


def test_a_line_through_an_obstacle_is_refused(robot):
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert episode.motion.move_arm(REACH_ARM_Q, FruitOutcome("x"), None, "reach") == ""
    q = episode.exec.q()
    tcp, axis = tcp_of(robot, q), robot.tcp_pose(q).rotation[:, 2]
    blocked = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box_at(tcp + 0.1 * axis)))
    planner = PickPlanner(robot, blocked, "de-astar", 0)
    line, why = planner.checked_line(q, tcp + 0.2 * axis, axis, episode.others(), None)
    assert line is None and "collision" in why


def test_an_unexpected_contact_stops_the_motion_and_the_arm_backs_out(robot):
    # MuJoCo has a box where the arm is going; the planner was not told about it.
    probe = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    goal_tcp = tcp_of(robot, _reach_goal(probe))
    world = build_world(
        dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box_at(goal_tcp, 0.04))), robot
    )
    episode = PickEpisode(world, "de-astar", 0, None)
    episode.planner = PickPlanner(robot, SCENE, "de-astar", 0)
    start = episode.exec.q()
    out = FruitOutcome("x")
    reason = episode.motion.move_arm(REACH_ARM_Q, out, None, "reach")
    assert "stopped, contact" in reason and "surprise" in reason
    assert episode.contact_stops == 1
    assert episode.contacts.attempt.steps_in_contact < 60  # stopped, not pressed on
    assert np.max(np.abs(episode.exec.q() - start)) < 0.02  # back where it came from
    assert episode.contacts.last_hit is None
    assert episode.motion.arm_history == []  # the motion was undone, nothing to retrace


def test_a_start_in_collision_is_escaped_by_retracing(robot):
    # The planner believes in a box around the tool that MuJoCo does not have: planning from
    # there says "start is in collision", as after a retreat that ends near a shelf board.
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert episode.motion.move_arm(REACH_ARM_Q, FruitOutcome("x"), None, "reach") == ""
    q = episode.exec.q()
    ghost = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box_at(tcp_of(robot, q))))
    episode.planner = PickPlanner(robot, ghost, "de-astar", 0)
    plan = episode.planner.arm_path(q, episode.planner.home, episode.others(), None)
    assert "start is in collision" in plan.reason
    assert episode.recover(None) == ""
    assert episode.escapes == 1
    assert episode._at_home()
    assert episode.contacts.total.steps_in_contact + episode.contacts.attempt.steps_in_contact == 0


def test_an_escape_with_the_fruit_in_the_cup_retraces_only_what_it_did_holding_it(robot):
    """Motions made before the cup took the fruit were free without it: retraced with the
    fruit in the cup they drag it through what the arm passed by (shelf seed 9303: 4 cm into
    a shelf panel). The escape with a payload stops where holding began."""
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert episode.motion.move_arm(REACH_ARM_Q, FruitOutcome("x"), None, "reach") == ""
    q = episode.exec.q()
    ghost = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box_at(tcp_of(robot, q))))
    episode.planner = PickPlanner(robot, ghost, "de-astar", 0)
    payload = Payload((0.0, 0.0, 0.165), 0.04)
    episode.motion.held_from = len(episode.motion.arm_history)  # took a fruit only now
    assert not episode.motion.escape(None, payload, FruitOutcome("x"))
    assert np.max(np.abs(episode.exec.q() - q)) < 1e-3  # nothing retraced
    episode.motion.held_from = 0  # the same reach made holding it: retraced
    assert episode.motion.escape(None, payload, FruitOutcome("x"))
    assert episode.escapes == 1


def test_a_held_fruit_touching_the_world_is_a_robot_contact(robot):
    """The fruit in the cup, off its stem, moves with the robot: MuJoCo contacts between it and
    the world count (with the robot's geoms they do not: the cup holds it)."""
    fruit = SCENE.fruit[0]
    box = box_at(np.add(fruit.pos, (0.0, 0.0, -0.5)), 0.05, "crate")
    world = build_world(dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box)), robot)
    episode = PickEpisode(world, "de-astar", 0, None)
    model, data = world.model, episode.data
    geom = model.geom(f"fruit/{fruit.name}").id
    joint = model.body(f"fruit/{fruit.name}").jntadr[0]
    adr = model.jnt_qposadr[joint]
    data.qpos[adr : adr + 3] = box.pos  # the fruit inside the crate
    mujoco.mj_forward(model, data)
    monitor = episode.contacts
    monitor.allow({geom})
    monitor.update(data)
    assert monitor.last_hit is None  # a fruit on its stem is not the robot
    monitor.hold(geom)
    monitor.update(data)
    assert monitor.last_hit is not None and monitor.last_hit[1] == "crate"
    assert "crate" in monitor.attempt.touched
    monitor.hold(None)
    monitor.update(data)
    assert monitor.last_hit is None


def test_what_a_held_fruit_rested_on_counts_once_it_is_drawn_clear(robot):
    """An orange taken 1 mm over its shelf board sags onto it in the cup as it is drawn back:
    that board is forgiven until the fruit has left it (`leave_rest`); anything else is not."""
    fruit = SCENE.fruit[0]
    board = box_at(np.add(fruit.pos, (0.0, 0.0, -0.5)), 0.05, "board")
    other = box_at(np.add(fruit.pos, (0.0, 0.6, -0.5)), 0.05, "panel")
    world = build_world(
        dataclasses.replace(SCENE, primitives=(*SCENE.primitives, board, other)), robot
    )
    episode = PickEpisode(world, "de-astar", 0, None)
    model, data = world.model, episode.data
    geom = model.geom(f"fruit/{fruit.name}").id
    adr = model.jnt_qposadr[model.body(f"fruit/{fruit.name}").jntadr[0]]
    on_board = np.add(board.pos, (0.0, 0.0, 0.05 + fruit.radius + 0.001))
    data.qpos[adr : adr + 3] = on_board  # 1 mm over the board
    mujoco.mj_forward(model, data)
    monitor = episode.contacts
    monitor.allow({geom})
    monitor.hold(geom, data)
    data.qpos[adr : adr + 3] = np.add(on_board, (0.0, 0.0, -0.003))  # sagged onto it
    mujoco.mj_forward(model, data)
    monitor.update(data)
    assert monitor.last_hit is None
    data.qpos[adr : adr + 3] = other.pos  # into something else: counted
    mujoco.mj_forward(model, data)
    monitor.update(data)
    assert monitor.last_hit is not None and monitor.last_hit[1] == "panel"
    monitor.leave_rest()
    data.qpos[adr : adr + 3] = np.add(on_board, (0.0, 0.0, -0.003))
    mujoco.mj_forward(model, data)
    monitor.update(data)
    assert monitor.last_hit is not None and monitor.last_hit[1] == "board"
