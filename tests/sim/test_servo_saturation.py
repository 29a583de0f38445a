"""A jolt that saturates an arm servo dies down (MuJoCo is the judge): every built-in arm,
compiled as the episode compiles it (the world's step and integrator), holding its home pose,
has each arm joint kicked to 6 rad/s and is back on its command within a second. With the
damping sized past the step's stability at saturation (`SERVO_DAMPING_STEPS`), the UR3's pan
and wrists chattered at +-effort every step and never came back."""

import mujoco
import numpy as np
import pytest

from picksim.robots.mujoco_builder import add_robot_to_spec
from picksim.robots.robot import load_robot
from picksim.robots.ur_source import UR_MODELS
from picksim.sim.world import TIMESTEP_S


@pytest.mark.parametrize("name", UR_MODELS)
def test_a_saturating_jolt_dies_down_on_every_arm_joint(name):
    robot = load_robot(name)
    spec = mujoco.MjSpec()
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    add_robot_to_spec(spec, robot)
    model = spec.compile()
    data = mujoco.MjData(model)
    q0 = robot.configuration(0.0, 0.0, 0.0)
    effort = model.actuator_forcerange[:, 1]
    for joint in range(3, robot.nq):
        data.qpos[:], data.qvel[:], data.ctrl[:] = q0, 0.0, q0
        mujoco.mj_forward(model, data)
        data.qvel[joint] = 6.0  # the cup striking a fruit (orchard 13402: the pan at 7 rad/s)
        mujoco.mj_step(model, data)
        assert abs(data.actuator_force[joint]) >= effort[joint] - 1e-6, "the jolt saturates"
        for _ in range(int(1.0 / TIMESTEP_S)):
            mujoco.mj_step(model, data)
        err = np.abs(data.qpos - q0)
        assert err.max() < 2e-3 and np.abs(data.qvel).max() < 0.02, (
            f"{name}: after a jolt of {robot.joint_names[joint]}, error {err.max():.3f} rad, "
            f"speed {np.abs(data.qvel).max():.2f} rad/s, force {data.actuator_force[joint]:.0f}"
        )
