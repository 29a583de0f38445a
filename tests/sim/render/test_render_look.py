"""The render-only model: lights, sky and floor material are added, and nothing that moves the
robot or the fruit changes: the same steps from the same state give bit-identical states."""

import mujoco
import numpy as np

from picksim.scenes import generators
from picksim.sim.render.look import render_model
from picksim.sim.world import build_world

STEPS = 300


def test_render_copy_has_lights_sky_and_floor_material(robot):
    world = build_world(generators.generate("orchard", 0), robot)
    model = render_model(world, 64, 48)
    assert world.model.nlight == 0  # the physics model is left as it was
    assert model.nlight == 2 and model.ntex == world.model.ntex + 2
    assert model.geom_matid[model.geom("scene/floor").id] >= 0
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (64, 48)
    assert model.vis.headlight.ambient[0] > world.model.vis.headlight.ambient[0]


def test_visual_additions_leave_dynamics_bit_identical(robot):
    world = build_world(generators.generate("orchard", 0), robot)
    model = render_model(world, 64, 48)
    physics = world.new_data()
    visual = mujoco.MjData(model)
    visual.qpos[:] = physics.qpos
    visual.ctrl[:] = physics.ctrl
    fruit = world.scene.fruit[0].name
    z0 = physics.qpos[world.model.joint(f"fruit/{fruit}").qposadr[0] + 2]
    for data, m in ((physics, world.model), (visual, model)):
        data.ctrl[world.actuator_ids[3:]] += 0.3  # the arm moves
        data.eq_active[m.equality(f"stem/{fruit}").id] = 0  # a fruit falls through the tree
        mujoco.mj_forward(m, data)
    contacts = 0
    for _ in range(STEPS):
        mujoco.mj_step(world.model, physics)
        mujoco.mj_step(model, visual)
        contacts += physics.ncon
    assert np.array_equal(physics.qpos, visual.qpos)
    assert np.array_equal(physics.qvel, visual.qvel)
    assert np.array_equal(physics.qacc, visual.qacc)
    # the comparison means something: the arm moved, the fruit fell, contacts were solved
    moved = np.abs(physics.qpos[world.qpos_adr[3:]] - world.start_configuration()[3:])
    assert moved.max() > 0.1
    assert physics.qpos[world.model.joint(f"fruit/{fruit}").qposadr[0] + 2] < z0 - 0.05
    assert contacts > 0
