"""The compiled batch IK and approach lines are IKSolver's and cartesian_line's (the
reachability oracle's answers rest on it)."""

import numpy as np

from picksim.planner.pick import reach_oracle
from picksim.planner.pick.batch_ik import BatchIK, solve_axis
from picksim.planner.pick.cartesian import (
    ACCEPT_RESIDUAL,
    POINT_SPACING_M,
    _solved_line,
    cartesian_line,
)
from picksim.planner.pick.stance import arm_seeds
from picksim.robots.ik import IKSolver, IKTarget


def _random_targets(robot, n: int, seed: int):
    from picksim.planner.pick.stance import _axis

    rng = np.random.default_rng(seed)
    targets, axes, seeds = [], [], []
    for k in range(n):
        bearing, tilt = rng.uniform(-np.pi, np.pi), rng.uniform(-1.0, 1.3)
        axis = _axis(bearing, tilt)
        xy = np.array([1.0, 0.0]) - rng.uniform(0.4, 1.3) * np.array(
            [np.cos(bearing + 0.5), np.sin(bearing + 0.5)]
        )
        arm = arm_seeds(robot)[k % 2] if k % 3 else rng.uniform(-np.pi, np.pi, 6)
        seeds.append(robot.configuration(xy[0], xy[1], bearing, arm))
        targets.append(np.array([1.0, 0.0, rng.uniform(0.3, 2.2)]) - 0.14 * axis)
        axes.append(axis)
    return np.array(targets), np.array(axes), np.array(seeds)


def test_batch_ik_and_lines_are_iksolver_and_cartesian_line(robot):
    ik = IKSolver(robot, max_iters=40)
    targets, axes, seeds = _random_targets(robot, 40, 3)
    qs, residual = BatchIK(robot, 40).solve(targets, axes, seeds)
    solved = 0
    for k in range(len(seeds)):
        ref = ik.solve(IKTarget(targets[k], axis=axes[k]), seeds[k], mode="whole-body", n_seeds=1)
        assert ref.ok == (residual[k] <= reach_oracle.IK_TOLERANCE)
        if ref.ok:
            solved += 1
            assert np.max(np.abs(ref.q - qs[k])) < 1e-9
    assert 10 <= solved < len(seeds)
    ok = residual <= reach_oracle.IK_TOLERANCE
    ends = targets[ok] + 0.102 * axes[ok]
    status, waypoints, points = BatchIK(robot).lines(qs[ok], ends, axes[ok])
    full = IKSolver(robot)
    for r, (q, end, axis) in enumerate(zip(qs[ok], ends, axes[ok])):
        line, why = _solved_line(full, q, end, axis, POINT_SPACING_M)  # point by point
        assert (line is not None) == (status[r] == 0), why
        if line is not None:
            assert np.max(np.abs(line - waypoints[r, : points[r] + 1])) < 1e-9


def test_cartesian_line_is_the_solvers_point_by_point_line(robot):
    """The line made by the compiled descents is the one IKSolver solves point by point (to
    1e-9), every point is on the line by Pinocchio's TCP pose, and a line the compiled path
    does not make (too many points for it, or a failure) is the solver's own, reason and all."""
    ik = IKSolver(robot)
    targets, axes, seeds = _random_targets(robot, 40, 5)
    qs, residual = BatchIK(robot).solve(targets, axes, seeds)
    made = failed = 0
    for q, target, axis, res in zip(qs, targets, axes, residual):
        if res > reach_oracle.IK_TOLERANCE:
            continue
        end = target + 0.102 * axis
        line, why = cartesian_line(ik, q, end, axis)
        ref, ref_why = _solved_line(ik, q, end, axis, POINT_SPACING_M)
        assert (line is None) == (ref is None) and why == ref_why
        if line is None:
            failed += 1
            continue
        made += 1
        assert line.shape == ref.shape and np.max(np.abs(line - ref)) < 1e-9
        p0 = robot.tcp_pose(q).translation
        n = len(line) - 1
        for k in range(1, n + 1):
            point = p0 + (end - p0) * (k / n)
            assert ik.residual(IKTarget(point, axis=axis), line[k]) <= ACCEPT_RESIDUAL
    assert made >= 10 and failed >= 1
    # 0.8 m: more points than the compiled path takes, so the solver makes it
    q, axis = qs[int(np.argmin(residual))], axes[int(np.argmin(residual))]
    end = robot.tcp_pose(q).translation - 0.8 * axis
    line, why = cartesian_line(ik, q, end, axis)
    ref, ref_why = _solved_line(ik, q, end, axis, POINT_SPACING_M)
    assert why == ref_why and (line is None) == (ref is None)
    assert line is None or np.array_equal(line, ref)


def test_solve_axis_is_iksolver_solve(robot):
    """Same verdicts as IKSolver.solve (both modes, one and two seeds), the same draws from
    the rng, and every accepted solution within tolerance by Pinocchio; the solutions agree
    (to 1e-9 from almost every seed: a descent that wanders near a limit may end apart)."""
    ik = IKSolver(robot)
    targets, axes, seeds = _random_targets(robot, 60, 7)
    solved = close = 0
    for k in range(len(seeds)):
        mode, n = ("whole-body", 2) if k % 2 else ("arm", 1)
        target = IKTarget(targets[k], axis=axes[k])
        ra, rb = np.random.default_rng(k), np.random.default_rng(k)
        got = solve_axis(ik, target, seeds[k], mode=mode, rng=ra, n_seeds=n)
        ref = ik.solve(target, seeds[k], mode=mode, rng=rb, n_seeds=n)
        assert got.ok == ref.ok
        assert ra.bit_generator.state == rb.bit_generator.state
        if got.ok:
            solved += 1
            assert ik.residual(target, got.q) <= 1e-4
            if mode == "arm":
                assert np.array_equal(got.q[robot.base_slice], seeds[k][robot.base_slice])
            close += np.max(np.abs(got.q - ref.q)) < 1e-9
    assert solved >= 15 and close >= solved - 1
