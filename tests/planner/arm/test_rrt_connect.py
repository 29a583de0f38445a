"""RRT-Connect and the hybrid search: they thread a slit the 0.4 rad lattice cannot, the same
seed gives the same path, the budget is counted in iterations, and the lattice still answers the
easy queries by itself."""

import numpy as np
import pytest

from picksim.planner.arm.hybrid_search import HybridOptions, HybridSearch
from picksim.planner.arm.lattice_astar import LatticeAStar
from picksim.planner.arm.problem import PlanProblem
from picksim.planner.arm.rrt_connect import RRTConnect, RRTOptions
from picksim.planner.budget import Budget, Status
from tests.planner.box_world import BoxWorld, wall_world, walled_in

SLIT = 0.03
"""Half width of the opening in the wall: far narrower than the lattice step."""


def slit_world(dof: int = 3) -> BoxWorld:
    """A wall at x = 0 across the whole box but for a slit at y = 0.3 (a 6 cm opening)."""
    below = (0.0, (-1.0 + 0.3 - SLIT) / 2, 0.05, (0.3 - SLIT + 1.0) / 2 + 0.01)
    above = (0.0, (1.0 + 0.3 + SLIT) / 2, 0.05, (1.0 - 0.3 - SLIT) / 2 + 0.01)
    return BoxWorld([below, above], dof=dof)


def _problem(world, seed=0, **kw):
    start, goal = np.full(world.dof, 0.0), np.full(world.dof, 0.0)
    start[0], goal[0] = -0.7, 0.7
    return PlanProblem(world, start, goal, seed=seed, **kw)


def _valid(world, path, resolution=0.005) -> bool:
    return bool(world.edges_valid(path[:-1], path[1:], resolution).all())


def test_the_lattice_cannot_thread_the_slit():
    out = LatticeAStar().plan(_problem(slit_world(), budget=Budget(max_expansions=3000)))
    assert not out.solved


def test_rrt_connect_threads_the_slit_and_repeats_itself():
    world = slit_world()
    a = RRTConnect(RRTOptions(range=0.3)).plan(_problem(world, seed=4))
    b = RRTConnect(RRTOptions(range=0.3)).plan(_problem(world, seed=4))
    assert a.solved, a.reason
    np.testing.assert_array_equal(a.waypoints, b.waypoints)
    assert a.stats.expanded == b.stats.expanded
    np.testing.assert_allclose(a.waypoints[0], _problem(world).start)
    np.testing.assert_allclose(a.waypoints[-1], _problem(world).goals[0])
    assert _valid(world, a.waypoints, 1.0 / 64.0)
    p = a.waypoints
    k = int(np.flatnonzero(np.sign(p[:-1, 0]) != np.sign(p[1:, 0]))[0])
    t = -p[k, 0] / (p[k + 1, 0] - p[k, 0])
    assert abs(p[k, 1] + t * (p[k + 1, 1] - p[k, 1]) - 0.3) < SLIT  # through the slit


def test_rrt_budget_is_iterations_and_no_path_is_exhausted():
    out = RRTConnect().plan(_problem(walled_in(3), budget=Budget(max_expansions=300)))
    assert out.status is Status.BUDGET_EXHAUSTED
    assert out.stats.expanded == 300


def test_hybrid_hands_the_slit_to_rrt_and_keeps_easy_queries_on_the_lattice():
    hard = HybridSearch(HybridOptions(stall_expansions=500, range=0.3)).plan(
        _problem(slit_world(), budget=Budget(max_expansions=20000))
    )
    assert hard.solved, hard.reason
    assert "rrt" in hard.stats.seconds  # the lattice gave up (its 0.4 rad nodes miss the slit)
    easy = HybridSearch(HybridOptions(stall_expansions=500)).plan(_problem(wall_world(3)))
    assert easy.solved and "rrt" not in easy.stats.seconds
    ref = LatticeAStar().plan(_problem(wall_world(3)))
    np.testing.assert_array_equal(easy.waypoints, ref.waypoints)


def test_hybrid_never_spends_more_than_the_budget():
    out = HybridSearch(HybridOptions(stall_expansions=200)).plan(
        _problem(walled_in(3), budget=Budget(max_expansions=700))
    )
    assert not out.solved
    assert out.stats.expanded <= 700
    assert "lattice" in out.reason and "rrt-connect" in out.reason


@pytest.mark.parametrize("bad", [{"range": -1.0}, {"stall_expansions": -5}, {"nope": 1}])
def test_bad_options_are_bad_input(bad):
    out = HybridSearch().plan(_problem(wall_world(3), options=bad))
    assert out.status is Status.BAD_INPUT and out.reason
