"""The compiled pulls (`pull_core`) against the batched Python pulls of `tighten`: the same
moves round by round and the same count of configurations, on picksim's UR5 among
obstacles (one sphere model, and two as AllOf) and on MBM problems."""

import numpy as np
import pytest

from picksim.planner.arm.lattice_astar import LatticeAStar
from picksim.planner.arm.problem import Budget, CountingChecker, PlanProblem
from picksim.planner.collision.sphere_checker import SphereChecker, packed_models
from picksim.planner.collision.validity import AllOf
from picksim.planner.formats.mbm import load_scenario
from picksim.planner.smoothing.tighten import TightenOptions, pull_rounds
from picksim.scenes.model import Primitive
from tests.paths import MBM

CLUTTER = [
    Primitive("crate", "box", (0.15, 0.15, 0.15), (0.55, 0.25, 0.55)),
    Primitive("post", "cylinder", (0.04, 0.6), (0.45, -0.3, 0.6)),
    Primitive("fruit", "sphere", (0.08,), (0.3, 0.45, 0.95)),
]
SLAB = [Primitive("slab", "box", (0.3, 0.3, 0.02), (0.5, 0.0, 1.25))]
OPTIONS = (
    TightenOptions(),
    TightenOptions(tighten_rounds=6, max_segments=(0.3, 0.1), fractions=(1.0, 0.5, 0.25)),
    TightenOptions(screen_resolution=0.2, tighten_rounds=2, max_segments=(0.5,)),
)


class Unpacked:
    """The same checker as something `packed_models` does not know: the Python pulls."""

    def __init__(self, inner):
        self.inner = inner
        self.dof, self.lower, self.upper = inner.dof, inner.lower, inner.upper

    def valid(self, qs):
        return self.inner.valid(qs)

    def edges_valid(self, a, b, resolution):
        return self.inner.edges_valid(a, b, resolution)


def _same_pulls(checker, path, opts):
    compiled, python = CountingChecker(checker), CountingChecker(Unpacked(checker))
    assert packed_models(checker) is not None and packed_models(python.inner) is None
    ours = pull_rounds(path, compiled, opts)
    theirs = pull_rounds(path, python, opts)
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    assert compiled.count == python.count
    return ours


def _paths(checker, around, rng, n):
    """Lattice paths between random free configurations within 1.5 rad of `around` (the
    pulls' usual input)."""
    out = []
    while len(out) < n:
        qs = np.clip(around + rng.uniform(-1.5, 1.5, (2, checker.dof)), checker.lower,
                     checker.upper)  # fmt: skip
        if not checker.valid(qs).all():
            continue
        query = PlanProblem(checker, qs[0], qs[1], Budget(max_expansions=3000))
        result = LatticeAStar().plan(query)
        if result.solved and len(result.waypoints) > 2:
            out.append(result.waypoints)
    return out


@pytest.mark.parametrize("models", [1, 2])
def test_compiled_pulls_are_the_python_pulls_for_the_ur5(robot, models):
    home = robot.configuration(0.0, 0.0, 0.0)
    arm = robot.joint_names[3:]

    def checker(obstacles):
        return SphereChecker.from_robot(robot, robot.spheres, obstacles, active_joints=arm,
                                        base_q=home)  # fmt: skip

    world = checker(CLUTTER) if models == 1 else AllOf(checker(CLUTTER), checker(SLAB))
    moved = 0
    for k, path in enumerate(_paths(world, home[3:], np.random.default_rng(models), 4)):
        history = _same_pulls(world, path, OPTIONS[k % len(OPTIONS)])
        moved += len(history) > 1
    assert moved >= 3  # the pulls did something to compare


@pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")
@pytest.mark.parametrize("scenario", ["box", "table_pick"])
def test_compiled_pulls_are_the_python_pulls_on_mbm(scenario):
    base = SphereChecker.from_urdf(MBM / "ur5_spherized.urdf", MBM / "ur5.srdf",
                                   [("fts_robotside", "wrist_2_link")])  # fmt: skip
    for p in load_scenario(MBM / f"{scenario}.json").problems[:3]:
        checker = base.with_obstacles(p.obstacles)
        result = LatticeAStar().plan(PlanProblem(checker, p.start, p.goal))
        assert result.solved
        for opts in OPTIONS:
            assert len(_same_pulls(checker, result.waypoints, opts)) > 1
