"""The MuJoCo robot is the Pinocchio description, compiled: same joints, same kinematics; for
every built-in robot (the Menagerie-style checks: compiles, holds its start pose, the two
simulators agree)."""

import json

import mujoco
import numpy as np
import pytest

from picksim.robots.mujoco_builder import add_robot_to_spec
from picksim.robots.robot import load_robot
from picksim.robots.ur_source import UR_MODELS

ROBOT_FILE = {
    "name": "tilted-ur5",
    "urdf": "package://example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
    "srdf": "package://example-robot-data/robots/ur_description/srdf/ur5.srdf",
    "mount": {"xyz": [0.12, 0.03, 0.62], "rpy": [0.0, 0.0, 0.4]},
    "home_q": [0.0, -2.2, 2.3, -1.67, -1.5708, 0.0],
    "reach_q": [-0.22, -1.24, 1.73, -3.63, -1.35, 0.0],
    "limits": {"velocity": [2.0, 2.0, 2.5, 3.0, 3.0, 3.0]},
}
"""A robot file with a turned, shifted mount and limit overrides: the same checks hold."""


@pytest.fixture(scope="module", params=(*UR_MODELS, "file"))
def robot(request, tmp_path_factory):
    if request.param != "file":
        return load_robot(request.param)
    path = tmp_path_factory.mktemp("robot") / "tilted_ur5.json"
    path.write_text(json.dumps(ROBOT_FILE))
    robot = load_robot(str(path))
    assert np.allclose(robot.limits.velocity[3:], ROBOT_FILE["limits"]["velocity"])
    return robot


@pytest.fixture(scope="module")
def mj(robot):
    spec = mujoco.MjSpec()
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.timestep = 0.002
    add_robot_to_spec(spec, robot)
    model = spec.compile()
    return model, mujoco.MjData(model)


def test_same_joint_names_and_order(robot, mj):
    model, _ = mj
    names = tuple(model.joint(i).name for i in range(model.njnt))
    assert names == robot.joint_names
    assert tuple(model.actuator(i).name for i in range(model.nu)) == robot.joint_names


def test_joint_ranges_are_radians_and_match_limits(robot, mj):
    model, _ = mj
    np.testing.assert_allclose(model.jnt_range[:, 0], robot.limits.lower)
    np.testing.assert_allclose(model.jnt_range[:, 1], robot.limits.upper)


def test_tcp_forward_kinematics_matches_pinocchio(robot, mj):
    """Pinocchio FK of the TCP equals MuJoCo's TCP site over 200 random configurations."""
    model, data = mj
    site = model.site("tcp").id
    rng = np.random.default_rng(7)
    lo = np.maximum(robot.limits.lower, -5.0)
    hi = np.minimum(robot.limits.upper, 5.0)
    worst = 0.0
    for _ in range(200):
        q = rng.uniform(lo, hi)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pose = robot.tcp_pose(q)
        worst = max(
            worst,
            np.abs(pose.translation - data.site_xpos[site]).max(),
            np.abs(pose.rotation - data.site_xmat[site].reshape(3, 3)).max(),
        )
    assert worst <= 1e-9


def test_every_link_pose_matches_pinocchio(robot, mj):
    import pinocchio as pin

    model, data = mj
    pdata = robot.model.createData()
    q = robot.configuration(0.3, -0.2, 0.7, np.array([0.4, -1.1, 1.3, -0.5, 0.9, 0.2]))
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    pin.framesForwardKinematics(robot.model, pdata, q)
    for b in range(1, model.nbody):
        name = model.body(b).name
        oMf = pdata.oMf[robot.frame_id(name)]
        np.testing.assert_allclose(data.xpos[b], oMf.translation, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(data.xmat[b].reshape(3, 3), oMf.rotation, atol=1e-12)


@pytest.mark.parametrize("pose", ("home", "reach"))
def test_holds_home_and_reach_poses_without_contacts_or_warnings(robot, mj, pose):
    model, data = mj
    mujoco.mj_resetData(model, data)
    arm = robot.home_arm_q if pose == "home" else robot.reach_arm_q
    q0 = robot.configuration(0.0, 0.0, 0.0, arm)
    data.qpos[:] = q0
    data.ctrl[:] = q0
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert np.abs(data.qpos - q0).max() < 1e-4
    assert data.ncon == 0
    assert not data.warning.number.any()


def test_srdf_pairs_excluded(robot, mj):
    model, _ = mj
    excluded = {
        frozenset(
            (
                model.body(model.exclude_signature[i] >> 16).name,
                model.body(model.exclude_signature[i] & 0xFFFF).name,
            )
        )
        for i in range(model.nexclude)
    }
    for a, b in robot.disabled_pairs:
        assert frozenset((a, b)) in excluded


def test_gravity_compensated_arm_and_massive_base(mj):
    model, _ = mj
    assert model.body("mobile_base").mass[0] > 50
    assert model.body_gravcomp[model.body("upper_arm_link").id] == 1.0
