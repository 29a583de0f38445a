"""Planning on a fixed CI-sized subset of the public MotionBenchMaker UR5 problems.

Every returned path must start and end exactly at start and goal and pass the 0.005 rad re-check
with the same sphere checker. No timing is asserted here (the benchmark reports times).
"""

import numpy as np
import pytest

from picksim.planner.arm.path import path_valid
from picksim.planner.arm.problem import Budget, PlanProblem
from picksim.planner.formats.mbm import load_scenario
from picksim.planner.registry import make_planner
from tests.paths import MBM

SUBSET = {"table_pick": (1, 2, 3, 4), "bookshelf_small": (1, 2, 3, 4), "box": (1, 2, 3, 4)}
pytestmark = pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")


@pytest.fixture(scope="module")
def base_checker():
    from picksim.planner.collision.sphere_checker import SphereChecker

    pairs = [("fts_robotside", "wrist_2_link")]
    return SphereChecker.from_urdf(MBM / "ur5_spherized.urdf", MBM / "ur5.srdf", pairs)


@pytest.mark.parametrize("scenario", sorted(SUBSET))
@pytest.mark.parametrize("name", ["de-astar", "improved-astar"])
def test_subset_paths_end_exactly_and_pass_the_dense_recheck(base_checker, scenario, name):
    planner = make_planner(name)
    problems = {p.index: p for p in load_scenario(MBM / f"{scenario}.json").problems}
    for index in SUBSET[scenario]:
        p = problems[index]
        checker = base_checker.with_obstacles(p.obstacles)
        query = PlanProblem(checker, p.start, p.goal, Budget(max_seconds=10.0), seed=index)
        result = planner.plan(query)
        assert result.solved, f"{scenario} {index}: {result.reason}"
        w = result.waypoints
        assert np.array_equal(w[0], p.start) and np.array_equal(w[-1], p.goal)
        assert path_valid(checker, w, 0.005), f"{scenario} {index}"
        assert result.stats.lengths["search"] >= result.stats.lengths.get("de", 0.0)
