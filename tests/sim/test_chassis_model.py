"""The planning model of the robot's own body agrees with MuJoCo: every arm pose in which MuJoCo
finds the arm touching the chassis, the pedestal or the bin is one the planner rejects.

Regression (shelf seed 500, orange_0_0_3): the planner did not model the pedestal; reaching
low, the upper arm ran into it, the shoulder stalled 0.14 rad behind its command and the arm
hit a shelf board that the command cleared by 1.8 cm. Every built-in arm: the UR3's upper arm
hull reaches 34 mm past its spheres, and 9 of 698 poses where MuJoCo finds it touching the
pedestal were let through while the pedestal check had only CHASSIS_MARGIN_M over the spheres
(orchard 21202 at sway 0.01, UR3: a contact on a path the spheres cleared). The other way too:
a pose MuJoCo finds far from the pedestal is one the planner's pedestal check accepts (a pad
over the whole upper arm, the shoulder's spheres included, rejected every pose).
"""

import mujoco
import numpy as np
import pytest

from picksim.planner.pick.pick_planner import PickPlanner
from picksim.planner.pick.robot_body import mount_links, pedestal_checker
from picksim.robots import parts
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate
from picksim.sim.robot_source import resolve_robot
from picksim.sim.world import build_world

BODY_PARTS = {"chassis", "pedestal", *(g.name for g in parts.bin_geoms())}
FAR_FROM_PEDESTAL_M = 0.06
"""Past the pedestal's CHASSIS_MARGIN_M and the largest hull pad (31 mm, the UR10's upper
arm), with room for a sphere that reaches past the mesh it covers."""


@pytest.fixture(scope="module", params=["ur5", "ur3", "ur10"])
def setup(request):
    robot = load_robot() if request.param == "ur5" else resolve_robot(request.param)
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


def test_every_pose_mujoco_finds_no_nearer_the_pedestal_than_home_passes_its_check(setup):
    """The converse: home passes the pedestal check, and so does every pose in which MuJoCo
    finds each moving link at least FAR_FROM_PEDESTAL_M from the pedestal, or no nearer than
    at home (the upper arm's shoulder end is 3 cm from it at every pose)."""
    robot, world, planner = setup
    model, data = world.model, world.new_data()
    pedestal = model.geom("pedestal").id
    fixed = {model.body(b).id for b in ("base_x_link", "base_y_link", "mobile_base",
                                        *mount_links(robot))}  # fmt: skip
    moving = [g for g in range(model.ngeom)
              if model.geom_bodyid[g] in world.robot_body_ids - fixed]  # fmt: skip
    check = pedestal_checker(robot, planner._arm_spheres, np.zeros(robot.nq))
    arm = robot.arm_slice

    def distances(q: np.ndarray) -> np.ndarray:
        data.qpos[world.qpos_adr] = q
        mujoco.mj_forward(model, data)
        return np.array([mujoco.mj_geomDistance(model, data, pedestal, g, 0.2, None)
                         for g in moving])  # fmt: skip

    home = robot.configuration(0.0, 0.0, 0.0, robot.home_arm_q)
    assert check.valid(home[arm][None])[0]
    enough = np.minimum(distances(home), FAR_FROM_PEDESTAL_M)
    rng = np.random.default_rng(5)
    lo, hi = robot.limits.lower[arm], robot.limits.upper[arm]
    clear = refused = 0
    for _ in range(1500):
        q = robot.configuration(
            0.0, 0.0, 0.0, rng.uniform(np.maximum(lo, -np.pi), np.minimum(hi, np.pi))
        )
        if np.all(distances(q) >= enough):
            clear += 1
            refused += not check.valid(q[arm][None])[0]
    assert clear > 50  # poses that keep every link as far off as home does
    assert refused == 0
