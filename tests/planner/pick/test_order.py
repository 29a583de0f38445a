"""Visiting orders against brute force (every permutation) on small random instances, and the
guarantees each method documents: two-opt never worse than nearest-first, DE never worse than
two-opt, exact equal to the optimum; all deterministic."""

import itertools

import numpy as np
import pytest

from picksim.planner.arm.timing import trapezoid_s
from picksim.planner.pick.order import (
    ORDERS,
    de_order,
    exact,
    finite,
    nearest_first,
    tour_cost,
    two_opt,
)
from picksim.planner.pick.order_names import DEFAULT_ORDER, EPISODE_ORDERS, PLANNED_ORDERS
from picksim.planner.pick.visit_plan import drive_seconds
from picksim.robots.limits import BASE_ACCELERATION, BASE_VELOCITY


def _instance(rng, n, asymmetric):
    points = rng.random((n + 1, 2)) * 5.0
    d = np.linalg.norm(points[:, None] - points[None], axis=2)
    if asymmetric:
        d = d + rng.random(d.shape) * 0.8
    np.fill_diagonal(d, 0.0)
    return d[0, 1:], d[1:, 1:]


@pytest.mark.parametrize("asymmetric", [False, True])
def test_exact_is_the_brute_force_optimum_and_the_others_keep_their_bounds(asymmetric):
    rng = np.random.default_rng(11 + asymmetric)
    above = 0
    for _ in range(25):
        n = int(rng.integers(2, 8))
        start, cost = _instance(rng, n, asymmetric)
        best = min(tour_cost(p, start, cost) for p in itertools.permutations(range(n)))
        got = {name: tour_cost(f(start, cost, 3), start, cost) for name, f in ORDERS.items()}
        assert got["exact"] == pytest.approx(best, abs=1e-9)
        assert got["two-opt"] <= got["nearest"] + 1e-9
        assert best - 1e-9 <= got["de"] <= got["two-opt"] + 1e-9
        for name in ORDERS:
            order = ORDERS[name](start, cost, 3)
            assert sorted(order.tolist()) == list(range(n)), name
        above += got["two-opt"] > best + 1e-9
    assert above > 0  # instances where local search is not optimal exist: the test can tell


def test_nearest_first_on_a_line_and_determinism():
    x = np.array([3.0, 1.0, 2.0, 5.0])
    start, cost = np.abs(x), np.abs(x[:, None] - x[None])
    assert nearest_first(start, cost).tolist() == [1, 2, 0, 3]
    rng = np.random.default_rng(5)
    start, cost = _instance(rng, 12, True)
    assert np.array_equal(de_order(start, cost, 7), de_order(start, cost, 7))
    assert np.array_equal(two_opt(start, cost), two_opt(start, cost))
    assert tour_cost(exact(start, cost), start, cost) <= tour_cost(two_opt(start, cost),
                                                                   start, cost) + 1e-9  # fmt: skip
    assert exact(np.zeros(0), np.zeros((0, 0))).tolist() == []


def test_trapezoid_times_match_the_closed_forms():
    v, a = 0.5, 0.5
    assert trapezoid_s(2.0, v, a) == pytest.approx(2.0 / v + v / a)  # cruises at v
    assert trapezoid_s(0.2, v, a) == pytest.approx(2 * np.sqrt(0.2 / a))  # never reaches v
    edge = v * v / a  # the two profiles meet where the cruise shrinks to nothing
    assert trapezoid_s(edge, v, a) == pytest.approx(2 * np.sqrt(edge / a))
    assert trapezoid_s(0.0, v, a) == 0.0 and trapezoid_s(-2.0, v, a) == trapezoid_s(2.0, v, a)
    (vx, _, vyaw), (ax, _, ayaw) = BASE_VELOCITY, BASE_ACCELERATION
    assert drive_seconds(0.0, np.pi) == pytest.approx(trapezoid_s(np.pi, vyaw, ayaw))
    assert drive_seconds(3.0, 0.1) == pytest.approx(trapezoid_s(3.0, vx, ax))
    assert drive_seconds(3.0, np.pi) == max(drive_seconds(3.0, 0), drive_seconds(0, np.pi))


def test_unreachable_visits_are_avoided_and_never_crash_held_karp():
    """Infinite drive costs (a stance no drive reaches from another: trellis seed 7011 crashed
    Held-Karp's read-back with them) count as UNREACHABLE_S: every method still returns a
    permutation, and exact is the brute-force optimum under that convention."""
    rng = np.random.default_rng(3)
    start, cost = _instance(rng, 6, True)
    cost[2, :] = np.inf  # nothing after stop 2 can be reached...
    cost[2, 2] = 0.0
    start[4] = np.inf
    fs, fc = finite(start, cost)
    best = min(tour_cost(p, fs, fc) for p in itertools.permutations(range(6)))
    for name, f in ORDERS.items():
        order = f(start, cost, 1)
        assert sorted(order.tolist()) == list(range(6)), name
    assert tour_cost(ORDERS["exact"](start, cost), fs, fc) == pytest.approx(best)
    assert ORDERS["exact"](start, cost)[-1] == 2  # ...so it goes last
    all_inf = np.full((4, 4), np.inf)
    assert sorted(exact(np.full(4, np.inf), all_inf).tolist()) == [0, 1, 2, 3]


def test_the_order_names_the_command_line_offers_are_the_orders_solved():
    assert tuple(o for o in ORDERS if o != "nearest") == PLANNED_ORDERS
    assert "nearest" in ORDERS and DEFAULT_ORDER in PLANNED_ORDERS
    assert len(set(EPISODE_ORDERS)) == len(EPISODE_ORDERS) == len(PLANNED_ORDERS) + 2
