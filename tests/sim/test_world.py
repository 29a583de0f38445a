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


def _tree(model: mujoco.MjModel, body: str) -> int:
    return int(model.body_treeid[model.body(body).id])


def _settle(world, data, seconds: float = 0.5) -> None:
    for _ in range(int(seconds / world.model.opt.timestep)):
        mujoco.mj_step(world.model, data)


def test_hanging_fruit_fall_asleep_and_the_robot_never_does(robot):
    """The fruit still on their stems sleep (MuJoCo skips them: most of a step's cost), the
    actuated robot stays awake."""
    scene = generators.generate("orchard", 0)
    world = build_world(scene, robot)
    data = world.new_data()
    _settle(world, data)
    fruit = [_tree(world.model, f"fruit/{f.name}") for f in scene.fruit]
    assert all(data.tree_asleep[t] >= 0 for t in fruit)
    assert data.tree_asleep[_tree(world.model, "mobile_base")] < 0


def test_a_sleeping_fruit_wakes_when_the_suction_weld_ties_it_to_the_moving_tool(robot):
    from picksim.robots.pinocchio_model import TOOL_FRAME
    from picksim.sim.episode.equality import activate_weld_here

    scene = generators.generate("orchard", 0)
    world = build_world(scene, robot)
    model, data = world.model, world.new_data()
    _settle(world, data)
    name = scene.fruit[0].name
    body = model.body(f"fruit/{name}").id
    assert data.tree_asleep[model.body_treeid[body]] >= 0
    model_eq = model.equality(f"stem/{name}").id
    data.eq_active[model_eq] = 0
    activate_weld_here(model, data, model.equality(f"suction/{name}").id)
    tool = model.body(TOOL_FRAME).id

    def in_tool_frame() -> np.ndarray:
        return data.xmat[tool].reshape(3, 3).T @ (data.xpos[body] - data.xpos[tool])

    held = in_tool_frame()
    data.ctrl[world.actuator_ids[3]] += 0.3  # the shoulder turns: the tool swings
    _settle(world, data, 1.0)
    assert data.tree_asleep[model.body_treeid[body]] < 0
    assert np.linalg.norm(data.xpos[body] - np.asarray(scene.fruit[0].pos)) > 0.1
    assert np.linalg.norm(in_tool_frame() - held) < 0.05  # carried along, as the weld holds it


def test_a_sleeping_fallen_fruit_wakes_when_the_robot_drives_into_it(robot):
    scene = generators.generate("orchard", 0)
    world = build_world(scene, robot)
    model, data = world.model, world.new_data()
    name = scene.fruit[0].name
    data.eq_active[model.equality(f"stem/{name}").id] = 0  # it falls, comes to rest, sleeps
    _settle(world, data, 3.0)
    body = model.body(f"fruit/{name}").id
    assert data.tree_asleep[model.body_treeid[body]] >= 0
    rest = data.xpos[body].copy()
    start = rest[:2] - [0.9, 0.0]  # the base 0.9 m short of it, then driven across it
    data.qpos[world.qpos_adr[:3]] = [*start, 0.0]
    data.ctrl[world.actuator_ids[:3]] = [*start, 0.0]
    _settle(world, data, 0.3)
    assert data.tree_asleep[model.body_treeid[body]] >= 0
    data.ctrl[world.actuator_ids[0]] = rest[0] + 0.9
    _settle(world, data, 3.0)
    assert np.linalg.norm(data.xpos[body][:2] - rest[:2]) > 0.1  # pushed away: it woke
