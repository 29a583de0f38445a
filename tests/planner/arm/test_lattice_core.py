"""The compiled lattice search against the Python one: the same path, expansions and check
counts, node for node, on MBM problems with sphere checkers (alone and as AllOf), for every
search variant; budgets end it the same way."""

import numpy as np
import pytest

from picksim.planner.arm.lattice_astar import CLASSIC, LatticeAStar, LatticeOptions
from picksim.planner.arm.problem import Budget, PlanProblem, Status
from picksim.planner.collision.sphere_checker import SphereChecker, packed_models
from picksim.planner.collision.validity import AllOf
from picksim.planner.formats.mbm import load_scenario
from picksim.scenes.model import Primitive
from tests.paths import MBM

pytestmark = pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")
VARIANTS = {
    "improved": LatticeOptions(),
    "unidirectional": LatticeOptions(bidirectional=False),
    "eager": LatticeOptions(lazy=False),
    "classic": CLASSIC,
}


@pytest.fixture(scope="module")
def base_checker():
    pairs = [("fts_robotside", "wrist_2_link")]
    return SphereChecker.from_urdf(MBM / "ur5_spherized.urdf", MBM / "ur5.srdf", pairs)


def _problems(scenario, indices):
    problems = {p.index: p for p in load_scenario(MBM / f"{scenario}.json").problems}
    return [problems[i] for i in indices]


def _same(query, options):
    python = LatticeAStar(options, compiled=False).plan(query)
    compiled = LatticeAStar(options).plan(query)
    assert compiled.status is python.status, (compiled.reason, python.reason)
    assert compiled.stats.expanded == python.stats.expanded
    assert compiled.stats.configs_checked == python.stats.configs_checked
    assert np.array_equal(compiled.waypoints, python.waypoints)
    return compiled


@pytest.mark.parametrize("variant", sorted(VARIANTS))
@pytest.mark.parametrize("scenario", ["box", "bookshelf_thin"])
def test_compiled_search_is_the_python_search(base_checker, scenario, variant):
    cap = 150 if VARIANTS[variant].lazy is False else 1500  # eager searches are slow in Python
    solved = 0
    for p in _problems(scenario, (1, 2, 3)):
        query = PlanProblem(base_checker.with_obstacles(p.obstacles), p.start, p.goal,
                            Budget(max_expansions=cap))  # fmt: skip
        solved += _same(query, VARIANTS[variant]).solved
    if VARIANTS[variant].lazy:  # the eager ones mostly use up their 150 expansions: same way
        assert solved == 3


def test_allof_checkers_and_a_dense_rerun_match(base_checker):
    """Two sphere models (the second adds a slab of its own) and a problem resolution finer
    than the search's, so the search re-runs densely on the shared node cache."""
    p = _problems("table_pick", (2,))[0]
    slab = Primitive("slab", "box", (0.4, 0.4, 0.02), (0.0, 0.0, -0.3))
    both = AllOf(base_checker.with_obstacles(p.obstacles), base_checker.with_obstacles([slab]))
    assert packed_models(both) is not None
    coarse = LatticeOptions(search_resolution=0.25)
    result = _same(PlanProblem(both, p.start, p.goal, resolution=0.005), coarse)
    assert result.solved


def test_budgets_end_the_compiled_search(base_checker):
    p = _problems("box", (1,))[0]
    checker = base_checker.with_obstacles(p.obstacles)
    few = _same(PlanProblem(checker, p.start, p.goal, Budget(max_expansions=3)), CLASSIC)
    assert few.status is Status.BUDGET_EXHAUSTED and few.stats.expanded == 3
    quick = LatticeAStar(CLASSIC).plan(
        PlanProblem(checker, p.start, p.goal, Budget(max_seconds=1e-9))
    )
    assert quick.status is Status.BUDGET_EXHAUSTED and quick.stats.expanded <= 32


def test_other_checkers_are_not_packed(base_checker):
    class Other:
        dof = 6

    assert packed_models(Other()) is None
    assert packed_models(AllOf(base_checker, Other())) is None
    floats, ints, foffs, ioffs = packed_models(AllOf(base_checker, base_checker))
    assert foffs.tolist() == [0, len(floats) // 2, len(floats)]
    assert ioffs.tolist() == [0, len(ints) // 2, len(ints)]
