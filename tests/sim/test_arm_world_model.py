"""The planning model of the arm among obstacles agrees with MuJoCo: every arm pose in which
MuJoCo finds the arm touching an obstacle is one the planner's arm checker rejects.

Regression (shelf seeds 1000-1049): during approaches the forearm touched shelf boards that
its spheres cleared by the 15 mm obstacle margin: the convex hulls MuJoCo collides bulge up to
30 mm past the spheres of the upper arm and forearm.
"""

import mujoco
import numpy as np
import pytest

from picksim.planner.pick.pick_planner import PickPlanner
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate
from picksim.sim.world import build_world

SCENE, SEED = "shelf", 1003


def _misses(robot, world, planner, rng, n) -> tuple[int, int]:
    data = world.new_data()
    model = world.model
    b = world.scene.base_start
    arm = robot.arm_slice
    lo, hi = robot.limits.lower[arm], robot.limits.upper[arm]
    q0 = robot.configuration(b.x, b.y, b.yaw)
    checker = planner.arm_checker(q0, list(world.scene.fruit), None)
    touching = missed = 0
    for _ in range(n):
        a = rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        q = q0.copy()
        q[arm] = a
        data.qpos[world.qpos_adr] = q
        mujoco.mj_forward(model, data)
        hit = False
        for c in data.contact[: data.ncon]:
            b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            r1, r2 = b1 in world.robot_body_ids, b2 in world.robot_body_ids
            hit |= c.dist <= 0 and r1 != r2
        if hit:
            touching += 1
            missed += bool(checker.valid(a[None])[0])
    return touching, missed


@pytest.fixture(scope="module")
def world():
    robot = load_robot()
    return robot, build_world(generate(SCENE, SEED), robot)


def test_every_pose_mujoco_finds_touching_an_obstacle_is_rejected(world):
    robot, w = world
    planner = PickPlanner(robot, w.scene, "de-astar", SEED)
    touching, missed = _misses(robot, w, planner, np.random.default_rng(5), 3000)
    assert touching > 300
    assert missed == 0
