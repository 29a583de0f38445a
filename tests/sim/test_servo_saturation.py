"""A jolt that saturates an arm servo dies down (MuJoCo is the judge): every built-in arm,
compiled as the episode compiles it (the world's step and integrator), holding its home pose,
has each arm joint kicked to 9 rad/s and is back on its command within a second. With the
damping sized past the step's stability at saturation (`SERVO_DAMPING_STEPS`), the UR3's pan
and wrists chattered at +-effort every step and never came back."""

import mujoco
import numpy as np
import pytest

from picksim.robots.mujoco_builder import add_robot_to_spec
from picksim.robots.robot import load_robot
from picksim.robots.ur_source import UR_MODELS
from picksim.sim.world import TIMESTEP_S


def _compiled(name: str):
    """The built-in arm `name`, compiled as the episode compiles it (the world's step and
    integrator): (robot, model, data)."""
    robot = load_robot(name)
    spec = mujoco.MjSpec()
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    add_robot_to_spec(spec, robot)
    model = spec.compile()
    return robot, model, mujoco.MjData(model)


@pytest.mark.parametrize("name", UR_MODELS)
def test_a_saturating_jolt_dies_down_on_every_arm_joint(name):
    robot, model, data = _compiled(name)
    q0 = robot.configuration(0.0, 0.0, 0.0)
    effort = model.actuator_forcerange[:, 1]
    for joint in range(3, robot.nq):
        data.qpos[:], data.qvel[:], data.ctrl[:] = q0, 0.0, q0
        mujoco.mj_forward(model, data)
        data.qvel[joint] = 9.0  # the cup striking a fruit (orchard 13402: the pan at 7 rad/s);
        # 6 rad/s no longer saturates the UR3's heaviest joints at half the damping
        mujoco.mj_step(model, data)
        assert abs(data.actuator_force[joint]) >= effort[joint] - 1e-6, "the jolt saturates"
        for _ in range(int(1.0 / TIMESTEP_S)):
            mujoco.mj_step(model, data)
        err = np.abs(data.qpos - q0)
        assert err.max() < 2e-3 and np.abs(data.qvel).max() < 0.02, (
            f"{name}: after a jolt of {robot.joint_names[joint]}, error {err.max():.3f} rad, "
            f"speed {np.abs(data.qvel).max():.2f} rad/s, force {data.actuator_force[joint]:.0f}"
        )


def _arm_holds(model, data, q0, steps: int) -> bool:
    """Whether the arm, released at rest at q0 with its servos commanded there, stays there."""
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return np.abs(data.qpos - q0).max() < 2e-3 and np.abs(data.qvel).max() < 0.02


@pytest.mark.parametrize("name", UR_MODELS)
def test_a_jolt_of_the_coupled_joints_dies_down_across_the_workspace(name):
    """The damping at saturation is explicit for the joints together, not one at a time: the
    shoulder lift, elbow and wrist 1 moving as one have less inertia than each joint alone
    (orchard seed 17404, sway 0.03, UR5: after a re-aim the three chattered at +-effort every
    step, 0.05 rad off a still command, until the tracking guard stopped the approach). Each of
    60 configurations the arm holds at rest gets its stiffest mode (the top eigenvector of
    M(q)^-1 Kv, MuJoCo's own mass matrix) kicked at 1, 3 and 6 rad/s; every kick dies down
    within a second. At the gains of SERVO_DAMPING_STEPS = 1.8 and 0.1 kp, 4 UR3, 41 UR5 and
    7 UR10 kicks (of 180 each) never did."""
    robot, model, data = _compiled(name)
    kv = -model.actuator_biasprm[:, 2]
    rng = np.random.default_rng(1)
    lo = np.maximum(robot.limits.lower[3:], -np.pi)
    hi = np.minimum(robot.limits.upper[3:], np.pi)
    steps = int(1.0 / TIMESTEP_S)
    held, failed = 0, []
    while held < 60:
        q0 = robot.configuration(0.0, 0.0, 0.0)
        q0[3:] = rng.uniform(lo, hi)
        data.qpos[:], data.qvel[:], data.ctrl[:] = q0, 0.0, q0
        mujoco.mj_forward(model, data)
        if not _arm_holds(model, data, q0, steps):
            continue  # a pose the arm cannot hold (self-contact, or gravity past its efforts)
        held += 1
        data.qpos[:], data.qvel[:] = q0, 0.0
        mujoco.mj_forward(model, data)
        mass = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, mass)
        rates, modes = np.linalg.eig(np.linalg.solve(mass, np.diag(kv)))
        mode = modes[:, np.argmax(rates.real)].real
        mode /= np.abs(mode).max()
        for speed in (1.0, 3.0, 6.0):
            data.qpos[:], data.qvel[:] = q0, speed * mode
            mujoco.mj_forward(model, data)
            if not _arm_holds(model, data, q0, steps):
                failed.append((np.round(q0[3:], 2).tolist(), speed))
    assert not failed, f"{name}: {len(failed)} kicks never died down, e.g. {failed[:3]}"
