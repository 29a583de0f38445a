"""Every generator's scenes compile with the robot, step warning-free, and the robot starts free."""

import mujoco
import numpy as np
import pytest

from picksim.scenes import generators
from picksim.sim.episode.hold_episode import check_start
from picksim.sim.world import build_world


@pytest.mark.parametrize("name", sorted(generators.GENERATORS))
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_scene_with_robot_steps_one_second_cleanly(robot, name, seed):
    world = build_world(generators.generate(name, seed), robot)
    data = world.new_data()
    assert world.robot_contacts(data) == []
    check_start(world, data)  # raises on contact or limits
    q0 = data.qpos[world.qpos_adr].copy()
    for _ in range(int(1.0 / world.model.opt.timestep)):
        mujoco.mj_step(world.model, data)
    assert not data.warning.number.any(), data.warning.number
    assert world.robot_contacts(data) == []
    assert np.abs(data.qpos[world.qpos_adr] - q0).max() < 1e-4


def test_robot_joint_indices_point_at_robot_joints(robot):
    world = build_world(generators.generate("orchard", 0), robot)
    for name, adr in zip(robot.joint_names, world.qpos_adr):
        assert world.model.jnt_qposadr[world.model.joint(name).id] == adr
    assert world.model.body("mobile_base").id in world.robot_body_ids
    fruit_body = next(b for b in range(world.model.nbody) if "fruit" in world.model.body(b).name)
    assert fruit_body not in world.robot_body_ids


def test_robot_contacts_detects_a_touch(robot):
    """Move the base onto a trunk: the contact list names robot and obstacle geoms."""
    scene = generators.generate("orchard", 0)
    world = build_world(scene, robot)
    data = world.new_data()
    trunk = next(p for p in scene.primitives if p.kind == "trunk")
    data.qpos[world.qpos_adr[:2]] = trunk.pos[:2]
    mujoco.mj_forward(world.model, data)
    contacts = world.robot_contacts(data)
    assert contacts and any(other == trunk.name for _, other, _ in contacts)
