"""The registry: names, option routing, and what every planner promises on a small world."""

import importlib.util

import numpy as np
import pytest

from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import Budget, PlanProblem, Status
from picksim.planner.registry import PLANNERS, make_planner
from tests.planner.box_world import BoxWorld, wall_world, walled_in

START, GOAL = [-0.5, 0.0], [0.5, 0.0]
HAS_OMPL = importlib.util.find_spec("ompl") is not None


def test_names_and_errors():
    assert {"astar", "improved-astar", "de-astar"} <= set(PLANNERS)
    assert ("ompl-rrtconnect" in PLANNERS) == HAS_OMPL
    with pytest.raises(ValueError, match="unknown planner"):
        make_planner("rrt*")
    with pytest.raises(ValueError, match="stepp"):
        make_planner("de-astar", stepp=0.2)
    with pytest.raises(ValueError):
        make_planner("astar", generations=3)


def test_options_reach_their_stage():
    p = make_planner("de-astar", step=0.2, rounds=5, generations=3, tighten_rounds=1)
    search, (cut, de), taut = p.search, p.refiners, p.finisher
    assert search.options.step == 0.2 and cut.options.rounds == 5 and de.options.generations == 3
    assert taut.options.tighten_rounds == 1
    assert make_planner("astar").options.weight == 1.0


@pytest.mark.parametrize("name", sorted(PLANNERS))
def test_every_planner_solves_ends_exactly_and_reports_bad_input(name):
    planner = make_planner(name)
    world = wall_world()
    result = planner.plan(PlanProblem(world, START, GOAL, Budget(max_seconds=5.0)))
    assert result.status is Status.SOLVED, result.reason
    w = result.waypoints
    assert np.array_equal(w[0], START) and np.array_equal(w[-1], GOAL)
    if name != "ompl-rrtconnect":  # OMPL's path is OMPL's: the benchmark re-checks it
        assert path_valid(world, w, 0.005)
    assert result.stats.seconds["search"] > 0 and result.stats.configs_checked > 0
    for start, goal, reason in [([0.0, 0.0], GOAL, "start is in collision"),
                                (START, [0.0, 0.3], "goal is in collision"),
                                (START, [2.0, 0.0], "outside the joint limits")]:  # fmt: skip
        bad = planner.plan(PlanProblem(world, start, goal))
        assert bad.status is Status.BAD_INPUT and reason in bad.reason


def test_de_astar_stages_shorten_and_the_finisher_checks_the_result():
    result = make_planner("de-astar").plan(PlanProblem(wall_world(), START, GOAL, seed=2))
    s = result.stats
    # the tightener checks its own path at the dense resolution ("recheck" only runs where
    # its input failed there)
    assert list(s.seconds)[:4] == ["search", "shortcut", "de", "tighten"]
    assert s.lengths["search"] >= s.lengths["shortcut"] >= s.lengths["de"] >= s.lengths["tighten"]
    assert s.lengths["tighten"] == pytest.approx(path_length(result.waypoints))
    assert path_valid(wall_world(), result.waypoints, 0.005)
    # around the wall's top corners (+-0.05, 0.6) the shortest path is 2 * 0.75 + 0.1; three
    # rounds of tightening take de's 2.09 to within 6 % of it
    assert 1.6 <= path_length(result.waypoints) < 1.6 * 1.06 < s.lengths["de"]
    assert s.total_seconds > 0


def test_de_astar_same_seed_same_path():
    planner = make_planner("de-astar")
    a = planner.plan(PlanProblem(wall_world(3), START + [0.3], GOAL + [-0.2], seed=7))
    b = planner.plan(PlanProblem(wall_world(3), START + [0.3], GOAL + [-0.2], seed=7))
    assert a.solved and np.array_equal(a.waypoints, b.waypoints)


def test_de_astar_statuses_pass_through():
    planner = make_planner("de-astar")
    # The lattice proves no lattice path, not no path: RRT-Connect then spends the budget.
    sealed = planner.plan(PlanProblem(walled_in(), START, GOAL, Budget(max_expansions=1500)))
    assert sealed.status is Status.BUDGET_EXHAUSTED and sealed.stats.expanded == 1500
    assert "not reachable on the 0.4 rad lattice" in sealed.reason and "rrt" in sealed.reason
    assert (
        make_planner("improved-astar").plan(PlanProblem(walled_in(), START, GOAL)).status
        is Status.NO_PATH
    )
    tight = planner.plan(PlanProblem(walled_in(), START, GOAL, Budget(max_expansions=2)))
    assert tight.status is Status.BUDGET_EXHAUSTED
    odd = planner.plan(PlanProblem(wall_world(), START, GOAL, options={"nope": 1}))
    assert odd.status is Status.BAD_INPUT and "nope" in odd.reason
    override = planner.plan(PlanProblem(wall_world(), START, GOAL, options={"generations": 2}))
    assert override.solved


def test_de_astar_result_passes_the_dense_check_when_coarse_stages_miss_a_thin_wall():
    """Stages check at 1/32 rad and miss a 12 mm wall; the final dense check must not."""
    world = BoxWorld([(0.0, -0.2, 0.006, 0.8)])
    for seed in range(3):
        planner = make_planner("de-astar", search_resolution=1 / 32)
        result = planner.plan(PlanProblem(world, START, GOAL, seed=seed))
        assert result.solved and path_valid(world, result.waypoints, 0.005)
        assert (result.waypoints[:, 1] > 0.6).any()
        # the coarse path failed the dense check, so the tightener could not vouch for it:
        # the re-check found one that passes and the tightener started again from there
        assert "recheck" in result.stats.seconds and "tighten" in result.stats.lengths
