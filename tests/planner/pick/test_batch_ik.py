"""The compiled batch IK and approach lines are IKSolver's and cartesian_line's (the
reachability oracle's answers rest on it)."""

import numpy as np

from picksim.planner.pick import reach_oracle
from picksim.planner.pick.batch_ik import BatchIK
from picksim.planner.pick.cartesian import cartesian_line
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
        line, why = cartesian_line(full, q, end, axis)
        assert (line is not None) == (status[r] == 0), why
        if line is not None:
            assert np.max(np.abs(line - waypoints[r, : points[r] + 1])) < 1e-9
