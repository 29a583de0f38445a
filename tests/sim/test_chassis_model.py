"""The planning model of the robot's own body agrees with MuJoCo: every arm pose in which MuJoCo
finds the arm touching the chassis, the pedestal or the bin is one the planner rejects.

Regression (shelf seed 500, orange_0_0_3): the planner did not model the pedestal; reaching
low, the upper arm ran into it, the shoulder stalled 0.14 rad behind its command and the arm
hit a shelf board that the command cleared by 1.8 cm.
"""

import mujoco
import numpy as np
import pytest

from picksim.planner.pick.pick_planner import PickPlanner
from picksim.robots import parts
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate
from picksim.sim.world import build_world

BODY_PARTS = {"chassis", "pedestal", *(g.name for g in parts.bin_geoms())}


@pytest.fixture(scope="module")
def setup():
    robot = load_robot()
    scene = generate("orchard", 0, rows=1, trees_per_row=1)
    return robot, build_world(scene, robot), PickPlanner(robot, scene, "de-astar", 0)


def _touches_body(world, data) -> bool:
    model = world.model
    for c in data.contact[: data.ncon]:
        if c.dist > 0:
            continue
        names = {model.geom(c.geom1).name, model.geom(c.geom2).name}
        if names & BODY_PARTS and len(names - BODY_PARTS) == 1:
            other = (names - BODY_PARTS).pop()
            body = model.geom_bodyid[model.geom(other).id]
            if body in world.robot_body_ids:
                return True
    return False


def _sweep(setup, touches, seed: int, n: int) -> tuple[int, int]:
    """Random arm poses (base at the origin): how many MuJoCo finds `touches`, and how many of
    those the planner's arm test (`chassis_clear`) lets through."""
    robot, world, planner = setup
    data = world.new_data()
    rng = np.random.default_rng(seed)
    arm = robot.arm_slice
    lo, hi = robot.limits.lower[arm], robot.limits.upper[arm]
    touching = missed = 0
    for _ in range(n):
        q = robot.configuration(
            0.0, 0.0, 0.0, rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        )
        data.qpos[world.qpos_adr] = q
        mujoco.mj_forward(world.model, data)
        if touches(world, data):
            touching += 1
            missed += planner.chassis_clear(q)
    return touching, missed


def test_every_pose_mujoco_finds_touching_the_body_is_rejected(setup):
    touching, missed = _sweep(setup, _touches_body, 7, 3000)
    assert touching > 50  # the sweep really reaches the body
    assert missed == 0


def _self_touch(world, data) -> bool:
    """MuJoCo finds two arm links (chassis, pedestal and bin aside) touching."""
    model = world.model
    for c in data.contact[: data.ncon]:
        names = {model.geom(c.geom1).name, model.geom(c.geom2).name}
        bodies = {model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]}
        if c.dist <= 0 and not names & BODY_PARTS and bodies <= world.robot_body_ids:
            return True
    return False


def test_every_pose_mujoco_finds_self_colliding_is_rejected(setup):
    # Regression (shelf seed 700): the tool folded against the forearm, MuJoCo's convex hulls
    # touched while the spheres kept 2.2 mm apart (up to 16 mm in random poses).
    touching, missed = _sweep(setup, _self_touch, 3, 4000)
    assert touching > 100
    assert missed == 0
