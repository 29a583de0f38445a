"""Timed paths respect limits, start and end at rest at the exact waypoints, and stay valid."""

import numpy as np
import pytest

from picksim.planner.arm.timing import joint_move_s, path_move_s, time_parametrize

V = np.array([1.0, 0.8, 1.5])
A = np.array([2.0, 1.0, 3.0])


def _check_limits(traj, slack=1.05):
    assert np.all(np.abs(traj.velocities) <= V * slack + 1e-9)
    acc = np.diff(traj.velocities, axis=0) / np.diff(traj.times)[:, None]
    assert np.all(np.abs(acc) <= A * slack + 1e-6)


def test_toppra_respects_limits_and_hits_endpoints():
    wp = np.array([[0, 0, 0], [1.0, 0.5, 0.2], [1.5, 1.0, 0.0], [0.3, 1.2, -0.4]])
    traj = time_parametrize(wp, V, A)
    assert traj.method == "toppra"
    np.testing.assert_allclose(traj.positions[0], wp[0], atol=1e-9)
    np.testing.assert_allclose(traj.positions[-1], wp[-1], atol=1e-9)
    np.testing.assert_allclose(traj.velocities[[0, -1]], 0.0, atol=1e-6)
    _check_limits(traj)


@pytest.mark.parametrize("seed", range(8))
def test_paths_with_corners_meet_the_limits_at_every_sample_and_are_not_slowed_more(seed):
    """TOPP-RA enforces limits at grid points only, and at the corners the spline's
    acceleration between them overshoots (7-16% on such paths): the timed
    samples stay within 0.2% of every limit, and the trajectory is no more than 3% slower than
    TOPP-RA's own (unchecked) parametrisation at the limits on a 16x finer uniform grid."""
    import toppra as ta
    import toppra.algorithm as ta_algo
    import toppra.constraint as ta_constraint

    from picksim.planner.arm.timing import _densify

    rng = np.random.default_rng(100 + seed)
    wp = np.cumsum(rng.uniform(-1.2, 1.2, (int(rng.integers(3, 7)), 3)), axis=0)
    traj = time_parametrize(wp, V, A)
    assert traj.method == "toppra"
    _check_limits(traj, slack=1.002)
    knots = _densify(wp, 0.05)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    fine = ta_algo.TOPPRA(
        [ta_constraint.JointVelocityConstraint(np.stack([-V, V], 1)),
         ta_constraint.JointAccelerationConstraint(np.stack([-A, A], 1))],
        ta.SplineInterpolator(s / s[-1], knots),
        gridpoints=np.linspace(0, 1, 64 * len(knots)),
        parametrizer="ParametrizeConstAccel",
    ).compute_trajectory(0.0, 0.0)  # fmt: skip
    assert fine.duration <= traj.duration <= 1.03 * fine.duration


def test_duration_is_not_slower_than_rest_to_rest():
    from picksim.planner.arm.timing import _segments

    wp = np.array([[0, 0, 0], [1.0, 0.5, 0.2], [1.5, 1.0, 0.0]])
    assert time_parametrize(wp, V, A).duration <= _segments(wp, V, A, 0.01).duration


@pytest.mark.parametrize("seed", range(6))
def test_joint_move_s_is_the_time_of_a_straight_time_optimal_move(seed):
    """Along a straight joint segment the time-optimal move is the slowest joint's
    trapezoid; the timing takes it to within 1% (and one sample), never less."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
    bound = joint_move_s(a, b, V, A)
    taken = time_parametrize(np.array([a, b]), V, A).duration
    assert bound <= taken + 0.01 <= bound * 1.01 + 0.02
    assert joint_move_s(a, a, V, A) == 0.0


class _SlabChecker:
    """Blocked: joint 0 in (0.3, 0.95 - gap) and joint 1 in (gap, 0.9), just inside a path
    corner at (0.95, 0)."""

    dof = 3
    lower = -np.full(3, 10.0)
    upper = np.full(3, 10.0)

    def __init__(self, gap: float) -> None:
        self.gap = gap

    def valid(self, qs):
        qs = np.atleast_2d(qs)
        x, y = qs[:, 0], qs[:, 1]
        return ~((x > 0.3) & (x < 0.95 - self.gap) & (y > self.gap) & (y < 0.9))

    def edges_valid(self, a, b, resolution):
        n = int(np.ceil(np.max(np.abs(b - a)) / resolution)) + 1
        ts = np.linspace(0, 1, n)[:, None, None]
        pts = a[None] + ts * (b - a)[None]
        return self.valid(pts.reshape(-1, 3)).reshape(n, -1).all(axis=0)

    def clearance(self, qs):
        return np.where(self.valid(qs), 1.0, -1.0)


@pytest.mark.parametrize("gap, method", [(1e-3, "toppra"), (2e-4, "segments")])
def test_where_the_spline_leaves_free_space_denser_knots_then_exact_segments(gap, method):
    # A sharp corner hugging the blocked region: the checked polyline is valid; the spline
    # through knots 0.05 apart cuts the corner; knots 4x closer stay out of a slab 1 mm off
    # the corner but not of one 0.2 mm off, where the exact segments are the answer.
    wp = np.array([[0.0, 0.0, 0.0], [0.95, 0.0, 0.0], [0.95, 1.0, 0.0]])
    checker = _SlabChecker(gap)
    assert checker.edges_valid(wp[:-1], wp[1:], 0.005).all()
    unchecked = time_parametrize(wp, V, A)
    assert not checker.valid(unchecked.positions).all()  # the spline does cut the corner
    traj = time_parametrize(wp, V, A, checker=checker)
    assert traj.method == method
    assert checker.valid(traj.positions).all()
    _check_limits(traj)


def test_exact_segments_run_through_waypoints_on_a_straight_run_without_stopping():
    """The planners' paths keep runs of waypoints in a straight line (lattice steps); the
    exact-segments timing runs through them as one segment: the same path, no stop at each
    (orchard 10044: a drop of 75 waypoints, 40 of them on such runs, 11.85 -> 7.55 s). A
    waypoint off the line, or one where the path turns back along it, is still stopped at."""
    corner = np.array([[0.0, 0.0, 0.0], [0.95, 0.0, 0.0], [0.95, 1.0, 0.0]])
    runs = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 0.0], [0.6, 0.0, 0.0], [0.95, 0.0, 0.0],
                     [0.95, 0.25, 0.0], [0.95, 0.5, 0.0], [0.95, 1.0, 0.0]])  # fmt: skip
    checker = _SlabChecker(2e-4)  # the splines cut the corner: exact segments
    one, many = (time_parametrize(w, V, A, checker=checker) for w in (corner, runs))
    assert one.method == many.method == "segments"
    assert many.duration == pytest.approx(one.duration, abs=0.02)
    assert checker.valid(many.positions).all()
    _check_limits(many)
    # out along the line, back along it, on again
    back = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0], [0.3, 0.0, 0.0], [0.95, 0.0, 0.0],
                     [0.95, 1.0, 0.0]])  # fmt: skip
    turned = time_parametrize(back, V, A, checker=checker)
    assert turned.duration > one.duration + 0.5
    reached = turned.positions[:, 0]
    assert reached.max() == pytest.approx(0.95) and np.any(np.isclose(reached, 0.6))


def test_single_waypoint_holds():
    traj = time_parametrize(np.array([[0.1, 0.2, 0.3]]), V, A)
    assert traj.duration == 0.0
    q, qd = traj.at(5.0)
    np.testing.assert_allclose(q, [0.1, 0.2, 0.3]) and np.testing.assert_allclose(qd, 0.0)


def test_at_times_is_at_at_every_time():
    """The executor samples a whole motion at once: the same numbers as `at`, one by one,
    past both ends too (held), and for a single waypoint."""
    rng = np.random.default_rng(2)
    for wp in (np.cumsum(rng.normal(0, 0.5, (4, 3)), axis=0), np.array([[0.1, 0.2, 0.3]])):
        traj = time_parametrize(wp, V, A)
        ts = (np.arange(int(np.ceil(traj.duration / 0.004)) + 40) + 1) * 0.004 - 0.02
        q, qd = traj.at_times(ts)
        for k, t in enumerate(ts):
            qk, qdk = traj.at(t)
            assert np.array_equal(q[k], qk) and np.array_equal(qd[k], qdk)


def test_sampling_interpolates():
    traj = time_parametrize(np.array([[0.0, 0, 0], [1.0, 0, 0]]), V, A)
    q, _ = traj.at(traj.duration / 2)
    assert q[0] == pytest.approx(0.5, abs=0.02)


@pytest.mark.parametrize("seed", range(4))
def test_path_move_s_is_the_trapezoid_on_a_straight_path_and_grows_with_detours(seed):
    """The visit plan's cheap arm-time estimate: on a straight path (however many collinear
    waypoints) long enough to reach full speed it is the time-optimal trapezoid, up to the
    spread of the joints' v/a (it speeds up at the slowest-accelerating joint's rate); a detour
    through a third point never makes it shorter."""
    rng = np.random.default_rng(seed)
    a, b = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3)
    b = a + 2.0 * (b - a) / np.max(np.abs(b - a))  # 2 rad on the farthest joint: cruises
    line = a + np.linspace(0.0, 1.0, int(rng.integers(2, 9)))[:, None] * (b - a)
    exact = joint_move_s(a, b, V, A)
    spread = float(np.max(V / A) - np.min(V / A))
    assert exact - 1e-9 <= path_move_s(line, V, A) <= exact + spread + 1e-9
    via = rng.uniform(-2, 2, 3)
    assert path_move_s(np.array([a, via, b]), V, A) >= path_move_s(np.array([a, b]), V, A)
    assert path_move_s(a[None], V, A) == 0.0
