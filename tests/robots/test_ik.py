"""IK reaches FK targets of random configurations; bad and unreachable targets give a status."""

import numpy as np
import pytest

from picksim.robots.ik import IKSolver, IKStatus, IKTarget


@pytest.fixture(scope="module")
def solver(robot):
    return IKSolver(robot)


def _random_targets(robot, rng, n):
    for _ in range(n):
        q = robot.configuration(0.0, 0.0, 0.0, rng.uniform(-np.pi, np.pi, 6))
        yield q, robot.tcp_pose(q)


@pytest.mark.parametrize("kind", ["pose", "axis"])
def test_reachable_targets_solved(robot, solver, kind):
    rng = np.random.default_rng(11)
    solved = 0
    for _q, pose in _random_targets(robot, rng, 200):
        if kind == "pose":
            target = IKTarget(pose.translation, rotation=pose.rotation)
        else:
            target = IKTarget(pose.translation, axis=pose.rotation[:, 2])
        res = solver.solve(target, robot.configuration(0, 0, 0), rng=rng)
        if res.ok:
            solved += 1
            assert res.residual <= 1e-4
            reached = robot.tcp_pose(res.q)
            assert np.linalg.norm(reached.translation - pose.translation) <= 1e-4
            if kind == "axis":
                assert reached.rotation[:, 2] @ pose.rotation[:, 2] >= np.cos(1e-4)
            assert robot.limits.within(res.q)
    assert solved >= 198


def test_arm_mode_keeps_base(robot, solver):
    rng = np.random.default_rng(3)
    q_seed = robot.configuration(1.5, -0.5, 0.3)
    q_goal = robot.configuration(1.5, -0.5, 0.3, np.array([0.2, -1.0, 1.2, -0.3, 0.8, 0.0]))
    pose = robot.tcp_pose(q_goal)
    res = solver.solve(IKTarget(pose.translation, axis=pose.rotation[:, 2]), q_seed, rng=rng)
    assert res.ok
    np.testing.assert_array_equal(res.q[robot.base_slice], q_seed[robot.base_slice])


def test_whole_body_moves_base_to_reach_far_target(robot, solver):
    rng = np.random.default_rng(5)
    target = IKTarget(np.array([2.5, 1.0, 1.0]), axis=np.array([1.0, 0.0, 0.0]))
    arm_only = solver.solve(target, robot.configuration(0, 0, 0), rng=rng, mode="arm")
    assert arm_only.status is IKStatus.NOT_CONVERGED
    whole = solver.solve(target, robot.configuration(0, 0, 0), rng=rng, mode="whole-body")
    assert whole.ok and whole.q[0] > 1.0


def test_unreachable_target_is_a_status(robot, solver):
    res = solver.solve(IKTarget(np.array([3.0, 0.0, 1.0])), robot.configuration(0, 0, 0))
    assert res.status is IKStatus.NOT_CONVERGED
    assert res.residual > 1.0 and "residual" in res.reason


@pytest.mark.parametrize(
    "target, mode",
    [
        (IKTarget(np.array([np.nan, 0.0, 1.0])), "arm"),
        (IKTarget(np.array([0.5, 0.0, 1.0]), axis=np.zeros(3)), "arm"),
        (IKTarget(np.array([0.5, 0.0, 1.0]), rotation=2 * np.eye(3)), "arm"),
        (IKTarget(np.array([0.5, 0.0, 1.0])), "sideways"),
    ],
)
def test_bad_input_is_a_status(robot, solver, target, mode):
    res = solver.solve(target, robot.configuration(0, 0, 0), mode=mode)
    assert res.status is IKStatus.BAD_INPUT and res.reason


def test_joint_limits_respected(robot, solver):
    rng = np.random.default_rng(8)
    for _q, pose in _random_targets(robot, rng, 20):
        res = solver.solve(IKTarget(pose.translation), robot.configuration(0, 0, 0), rng=rng)
        assert np.all(res.q >= robot.limits.lower) and np.all(res.q <= robot.limits.upper)
