"""`AllOf`: valid where every checker says valid. Over `SphereChecker`s it answers in one
compiled call (`sphere_models.valid_rows`, `edges_all`; the joints posed once for models of one
robot); its verdicts must be those of the checkers asked in turn, for configurations and
edges, bad rows included, nested or not, and with a checker that is not compiled (then it
asks them in turn)."""

import numpy as np
import pytest

from picksim.planner.collision.coal_reference import CoalChecker
from picksim.planner.collision.sphere_checker import SphereChecker
from picksim.planner.collision.sphere_models import models
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD, AllOf
from picksim.scenes.model import Primitive
from tests.planner.collision.test_sphere_checker import arm_files  # noqa: F401 (fixture)


def _box(name: str, x: float, y: float) -> Primitive:
    return Primitive(name, "box", (0.05, 0.05, 0.05), (x, y, 0.0))


@pytest.fixture(scope="module")
def checkers(arm_files):  # noqa: F811
    a = SphereChecker.from_urdf(*arm_files, obstacles=[_box("a", 0.6, 0.3)])
    b = SphereChecker.from_urdf(*arm_files, obstacles=[_box("b", -0.5, 0.4)], margin=0.02)
    c = SphereChecker.from_urdf(*arm_files, obstacles=[_box("c", 0.2, -0.7)])
    return a, b, c


def _rows(rng, n):
    qs = rng.uniform(-3.2, 3.2, (n, 2))  # some outside the +-3 limits
    qs[::97] = np.nan
    return qs


def test_verdicts_are_those_of_the_checkers_in_turn(checkers):
    a, b, c = checkers
    rng = np.random.default_rng(0)
    qs = _rows(rng, 4000)
    ends = qs + rng.normal(0.0, 0.3, qs.shape)
    for all_of in (AllOf(a, b, c), AllOf(a, AllOf(b, c))):
        _, (_, shared, _) = models(*all_of._compiled().packed)
        assert shared.tolist() == [False, True, True]  # one robot: its joints posed once
        want = a.valid(qs) & b.valid(qs) & c.valid(qs)
        assert 0.2 < want.mean() < 0.9  # both verdicts common
        assert np.array_equal(all_of.valid(qs), want)
        for res in (DEFAULT_EDGE_RESOLUTION_RAD, 0.1):
            want = (a.edges_valid(qs, ends, res) & b.edges_valid(qs, ends, res)
                    & c.edges_valid(qs, ends, res))  # fmt: skip
            assert 0.05 < want.mean() < 0.9
            assert np.array_equal(all_of.edges_valid(qs, ends, res), want)


def test_bad_shapes_and_a_checker_not_compiled_keep_the_checkers_in_turn(arm_files, checkers):  # noqa: F811
    a, b, _ = checkers
    both = AllOf(a, b)
    assert not both.valid(np.zeros((3, 5))).any()
    assert not both.edges_valid(np.zeros((2, 2)), np.zeros((3, 2)), 0.01).any()
    with pytest.raises(ValueError):
        both.edges_valid(np.zeros((1, 2)), np.ones((1, 2)), 0.0)
    coal = CoalChecker.from_urdf(*arm_files, obstacles=[_box("b", -0.5, 0.4)])
    mixed = AllOf(a, coal)
    assert mixed._compiled() is None
    qs = _rows(np.random.default_rng(1), 300)
    assert np.array_equal(mixed.valid(qs), a.valid(qs) & coal.valid(qs))
