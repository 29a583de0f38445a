"""The robot description: joint order, limits in one place, where the UR5 comes from."""

import numpy as np
import pytest

from picksim.robots import ur_source
from picksim.robots.limits import BASE_JOINTS
from picksim.robots.srdf import disabled_collision_pairs


def test_joint_order_is_base_then_ur5(robot):
    assert robot.joint_names == BASE_JOINTS + ur_source.UR_JOINTS
    assert robot.nq == 9


def test_limits_cover_every_joint_and_are_positive(robot):
    lim = robot.limits
    for arr in (lim.lower, lim.upper, lim.velocity, lim.acceleration, lim.effort):
        assert arr.shape == (9,)
    assert np.all(lim.upper > lim.lower)
    assert np.all(lim.velocity > 0) and np.all(lim.acceleration > 0) and np.all(lim.effort > 0)
    # UR5 values from the URDF
    assert lim.velocity[3] == pytest.approx(3.15) and lim.effort[8] == pytest.approx(28.0)


def test_limit_checks_name_the_joint(robot):
    q = robot.configuration(0, 0, 0)
    q[4] = 10.0  # shoulder_lift_joint
    q[5] = np.nan  # elbow_joint
    assert not robot.limits.within(q)
    problems = robot.limits.violations(q)
    assert any("shoulder_lift_joint" in p for p in problems)
    assert any("elbow_joint" in p and "nan" in p for p in problems)


def test_srdf_pairs_read_from_example_robot_data():
    pairs = disabled_collision_pairs(ur_source.ur_srdf())
    assert ("base_link", "shoulder_link") in pairs and len(pairs) == 10


def test_missing_distribution_is_a_clear_error(monkeypatch):
    import importlib.metadata

    def missing(name):
        raise importlib.metadata.PackageNotFoundError(name)

    ur_source.share_dir.cache_clear()
    monkeypatch.setattr(importlib.metadata, "distribution", missing)
    with pytest.raises(ur_source.RobotDataMissing, match="example-robot-data"):
        ur_source.share_dir()
    ur_source.share_dir.cache_clear()


def test_tcp_points_out_of_the_tool(robot):
    import pinocchio as pin

    q = robot.configuration(0, 0, 0)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    tool0 = data.oMf[robot.frame_id("tool0")]
    tcp = data.oMf[robot.tcp_frame_id]
    offset = tcp.translation - tool0.translation
    assert np.linalg.norm(offset) == pytest.approx(0.12)
    assert offset @ tcp.rotation[:, 2] == pytest.approx(0.12)


@pytest.mark.parametrize("arm_name", ["ur3", "ur5", "ur10"])
def test_an_arm_turned_toward_a_reference_keeps_every_placement(arm_name):
    """Whole turns on the joints whose range spans more than one: every frame where it was
    (Pinocchio's forward kinematics), every joint in its limits and within half a turn of the
    reference where that equivalent keeps TURN_LIMIT_MARGIN_RAD from the limits, the others
    (the +-pi elbow, or an equivalent by a limit) as they were."""
    import pinocchio as pin

    from picksim.robots.robot import TURN_LIMIT_MARGIN_RAD, load_robot

    robot = load_robot(arm_name)
    arm = robot.arm_slice
    lo, hi = robot.limits.lower[arm], robot.limits.upper[arm]
    wide = hi - lo > 2 * np.pi + 1e-6
    assert wide.sum() == 5 and not wide[2]  # every joint but the elbow (+-pi)
    assert np.array_equal(robot.turnable, wide)
    rng = np.random.default_rng(7)
    data_a, data_b = robot.model.createData(), robot.model.createData()
    for _ in range(200):
        q = robot.configuration(*rng.uniform(-1, 1, 3), rng.uniform(lo, hi))
        ref = rng.uniform(-np.pi, np.pi, 6)
        turned = q.copy()
        turned[arm] = robot.arm_turned_toward(q[arm], ref)
        steps = (turned[arm] - q[arm]) / (2 * np.pi)
        assert np.allclose(steps, np.round(steps)) and np.all(steps[~wide] == 0)
        assert np.all((turned[arm] >= lo) & (turned[arm] <= hi))
        nearest = q[arm] + 2 * np.pi * np.round((ref - q[arm]) / (2 * np.pi))
        near_limit = np.minimum(nearest - lo, hi - nearest) < TURN_LIMIT_MARGIN_RAD
        assert np.all(np.abs(turned[arm] - ref)[wide & ~near_limit] <= np.pi + 1e-9)
        assert np.all((turned[arm] == q[arm])[near_limit])
        pin.framesForwardKinematics(robot.model, data_a, q)
        pin.framesForwardKinematics(robot.model, data_b, turned)
        for a, b in zip(data_a.oMf, data_b.oMf):
            assert np.allclose(a.homogeneous, b.homogeneous, atol=1e-9)
    home = robot.arm_turned_toward(robot.home_arm_q + 2 * np.pi * np.array([0, 1, 0, 1, 1, 0]))
    assert np.allclose(home, robot.home_arm_q)  # home by default
    # home's pan and wrist 3 (0 rad) a turn round would sit on their limits (+-2 pi): a goal
    # the servo overshoots past the limit, so they stay where they are
    far = robot.arm_turned_toward(robot.home_arm_q, np.array([5.0, -2.2, 2.3, -1.67, -1.57, 5.0]))
    assert np.array_equal(far, robot.home_arm_q)


@pytest.mark.parametrize("arm_name", ["ur3", "ur5", "ur10"])
def test_arm_turns_are_every_placement_a_joint_a_turn_round(arm_name):
    """`arm_turns`: each row is q with one turnable joint +-2 pi (every frame where it was,
    Pinocchio's forward kinematics), TURN_LIMIT_MARGIN_RAD inside the limits; every such
    equivalent is there, and none other."""
    import pinocchio as pin

    from picksim.robots.robot import TURN_LIMIT_MARGIN_RAD, load_robot

    robot = load_robot(arm_name)
    arm = robot.arm_slice
    lo, hi = robot.limits.lower[arm], robot.limits.upper[arm]
    rng = np.random.default_rng(11)
    data_a, data_b = robot.model.createData(), robot.model.createData()
    for _ in range(50):
        q = robot.configuration(*rng.uniform(-1, 1, 3), rng.uniform(lo, hi))
        turns = robot.arm_turns(q[arm])
        margin = TURN_LIMIT_MARGIN_RAD
        expected = {
            (j, s)
            for j in np.flatnonzero(robot.turnable)
            for s in (1, -1)
            if lo[j] + margin <= q[arm][j] + s * 2 * np.pi <= hi[j] - margin
        }
        seen = set()
        pin.framesForwardKinematics(robot.model, data_a, q)
        for row in turns:
            steps = (row - q[arm]) / (2 * np.pi)
            (j,) = np.flatnonzero(np.abs(steps) > 0.5)
            assert np.isclose(abs(steps[j]), 1.0) and robot.turnable[j]
            seen.add((int(j), int(np.sign(steps[j]))))
            turned = q.copy()
            turned[arm] = row
            pin.framesForwardKinematics(robot.model, data_b, turned)
            for a, b in zip(data_a.oMf, data_b.oMf):
                assert np.allclose(a.homogeneous, b.homogeneous, atol=1e-9)
        assert seen == expected and len(turns) == len(expected)
