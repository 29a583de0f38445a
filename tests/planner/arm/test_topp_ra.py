"""The compiled TOPP-RA gives toppra's path velocities (its reference implementation) and its
constant-acceleration timing; a straight move takes the analytic bang-bang time."""

import numpy as np
import pytest
import toppra as ta
import toppra.algorithm as ta_algo
import toppra.constraint as ta_constraint

from picksim.planner.arm import topp_ra
from picksim.planner.arm.timing import trapezoid_s


def _problem(seed: int):
    rng = np.random.default_rng(seed)
    dof = int(rng.integers(2, 7))
    knots = np.cumsum(rng.uniform(-0.6, 0.6, (int(rng.integers(3, 30)), dof)), axis=0)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    path = ta.SplineInterpolator(s / s[-1], knots)
    grid = np.linspace(0.0, 1.0, int(rng.integers(50, 600)))
    return path, grid, rng.uniform(0.5, 3.2, dof), rng.uniform(1.0, 12.0, dof)


def _toppra(path, grid, vmax, amax):
    algo = ta_algo.TOPPRA(
        [ta_constraint.JointVelocityConstraint(np.stack([-vmax, vmax], 1)),
         ta_constraint.JointAccelerationConstraint(np.stack([-amax, amax], 1))],
        path, gridpoints=grid, parametrizer="ParametrizeConstAccel",
    )  # fmt: skip
    traj = algo.compute_trajectory(0.0, 0.0)
    return traj, algo.problem_data.sd_vec


@pytest.mark.parametrize("seed", range(12))
def test_path_speeds_are_toppras(seed):
    path, grid, vmax, amax = _problem(seed)
    traj, reference = _toppra(path, grid, vmax, amax)
    speeds = topp_ra.path_speeds(path(grid, 1), path(grid, 2), grid, vmax, amax)
    assert speeds is not None and speeds[0] == 0.0 and speeds[-1] == 0.0
    np.testing.assert_allclose(speeds, reference, rtol=0, atol=1e-6 * reference.max())
    timing = topp_ra.ConstantAcceleration(grid, speeds)
    assert timing.duration == pytest.approx(traj.duration, rel=1e-6)
    # The limits hold at both ends of every grid interval (where TOPP-RA enforces them), to
    # the 0.01% by which the forward pass steps back inside the next controllable set (which
    # moves the interval's acceleration; toppra's own result overshoots by as much).
    d1, d2 = path(grid, 1), path(grid, 2)
    assert np.all(np.abs(d1 * speeds[:, None]) <= vmax * (1 + 1e-9))
    for end in (slice(None, -1), slice(1, None)):
        accel = d2[end] * speeds[end, None] ** 2 + d1[end] * timing.accels[:, None]
        assert np.all(np.abs(accel) <= amax * (1 + 1e-4))


@pytest.mark.parametrize("seed", range(4))
def test_constant_acceleration_samples_are_toppras(seed):
    path, grid, vmax, amax = _problem(50 + seed)
    traj, reference = _toppra(path, grid, vmax, amax)
    timing = topp_ra.ConstantAcceleration(grid, reference)
    assert timing.duration == traj.duration
    t = np.linspace(0.0, traj.duration, 777)
    s, sd = timing.at(t)
    np.testing.assert_allclose(path(s), traj(t), rtol=0, atol=1e-12)
    np.testing.assert_allclose(path(s, 1) * sd[:, None], traj(t, 1), rtol=0, atol=1e-12)


@pytest.mark.parametrize("distance", [0.05, 0.4, 2.5])
def test_a_straight_move_takes_the_bang_bang_time(distance):
    """Along a straight line the optimum is the trapezoid of the binding joint; TOPP-RA's
    grid (constant acceleration between points, 0.01% margins) comes within 1% of it."""
    direction = np.array([1.0, -0.5, 0.25])
    vmax, amax = np.array([1.0, 1.0, 1.0]), np.array([3.0, 3.0, 3.0])
    path = ta.SplineInterpolator([0.0, 1.0], np.array([np.zeros(3), distance * direction]))
    grid = np.linspace(0.0, 1.0, 400)
    speeds = topp_ra.path_speeds(path(grid, 1), path(grid, 2), grid, vmax, amax)
    expected = trapezoid_s(distance, 1.0, 3.0)
    duration = topp_ra.ConstantAcceleration(grid, speeds).duration
    assert expected <= duration <= 1.01 * expected
