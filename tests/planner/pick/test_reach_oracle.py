"""The reachability oracle: open-space fruit are reachable, boxed-in and too-high fruit are not
(with a why), it finds every fruit the fast stance search finds, it repeats itself exactly; the
reasons it counts on batches are check_candidate's."""

import numpy as np
import pytest

from picksim.planner.pick import reach_verdict
from picksim.planner.pick.pick_planner import PickPlanner
from picksim.planner.pick.reach_oracle import ReachOracle, reason_class, ripe_fruit
from picksim.planner.pick.stance import Stance, check_candidate
from picksim.scenes import generators
from picksim.scenes.model import BasePose, FloorBounds, Fruit, Primitive, Scene


def _fruit(name: str, pos: tuple[float, float, float]) -> Fruit:
    return Fruit(name, pos, 0.04, (pos[0], pos[1], pos[2] + 0.05), 10.0)


@pytest.fixture(scope="module")
def toy():
    """Open floor; one fruit in the open ahead of the robot, one inside a closed box, one 3 m
    up."""
    scene = Scene(
        name="toy",
        generator="test",
        seed=0,
        params=(),
        floor=FloorBounds(-3.0, 3.0, -3.0, 3.0),
        base_start=BasePose(-1.0, 0.0, 0.0),
        primitives=(Primitive("crate", "box", (0.25, 0.25, 0.25), (0.6, 1.6, 1.0), kind="wall"),),
        fruit=(
            _fruit("a_open", (0.6, 0.0, 1.0)),
            _fruit("b_boxed", (0.6, 1.6, 1.0)),
            _fruit("c_high", (0.6, -1.6, 3.0)),
        ),
    )
    return scene


@pytest.fixture(scope="module")
def toy_oracle(robot, toy):
    return ReachOracle(robot, toy, seed=0)


def test_open_space_fruit_is_reachable(toy, toy_oracle):
    out = toy_oracle.reach(toy.fruit[0])
    assert out.reachable and out.name == "a_open"
    stance = out.why["stance"]
    assert len(stance["base"]) == 3 and len(stance["q"]) == 9
    assert np.linalg.norm(stance["axis"]) == pytest.approx(1.0, abs=1e-3)
    assert out.why["level"] == reach_verdict.LEVEL_NAMES[0]  # the fast search's own candidates


def test_a_stance_refused_by_the_callers_test_is_counted_and_the_search_goes_on(toy, robot):
    """`reach(fruit, accept, max_refused)`: a stance that passes every test is put to
    `accept`; one it refuses is counted under its reason and the search goes on to another
    stance, up to `max_refused` refusals, after which the search stops, incomplete."""
    fruit = toy.fruit[0]
    first = ReachOracle(robot, toy, seed=0).reach(fruit)
    assert first.reachable
    asked = []

    def refuse_the_first(q, axis, contact):
        asked.append(np.asarray(q).copy())
        return (None, "no arm path from home (budget_exhausted)") if len(asked) == 1 else (q, "")

    other = ReachOracle(robot, toy, seed=0).reach(fruit, refuse_the_first, 2)
    assert other.reachable and len(asked) == 2
    assert np.allclose(asked[0], first.q) and np.allclose(other.q, asked[1])
    assert not np.allclose(other.q, first.q)
    refused = ReachOracle(robot, toy, seed=0).reach(fruit, lambda *a: (None, "no way (x)"), 1)
    assert not refused.reachable and refused.why["search"] == "budget exhausted"
    assert refused.why["reasons"].get("no way") == 1  # its reason, without the particulars


def test_boxed_and_high_fruit_are_unreachable_with_why(toy, toy_oracle):
    boxed = toy_oracle.reach(toy.fruit[1])
    assert not boxed.reachable and boxed.why["search"] == "complete"
    assert "collision" in boxed.why["reason"] and boxed.why["axes_pruned"]
    high = toy_oracle.reach(toy.fruit[2])
    assert not high.reachable and high.why["ik_solves"] == 0 and high.why["candidates"] == 0
    assert high.why["reason"] == "pre-grasp beyond the arm's reach from the floor"
    assert list(high.why["axes_pruned"]) == [high.why["reason"]]


def test_run_takes_the_episode_fruit(toy, toy_oracle):
    assert [f.name for f in ripe_fruit(toy, 2)] == ["a_open", "b_boxed"]
    assert [r.name for r in toy_oracle.run(fruits=1)] == ["a_open"]


@pytest.fixture(scope="module")
def trellis(robot):
    scene = generators.generate("trellis", 100)
    return scene, PickPlanner(robot, scene, "de-astar", 100)


def test_oracle_finds_every_fruit_the_stance_search_finds(robot, trellis):
    scene, planner = trellis
    q0 = robot.configuration(scene.base_start.x, scene.base_start.y, scene.base_start.yaw)
    oracle = ReachOracle(robot, scene, seed=100)
    found = 0
    for fruit in ripe_fruit(scene)[8:12]:  # tomato_1_0 .. tomato_1_3
        stance = planner.stance(fruit, q0, list(scene.fruit), np.random.default_rng(0))
        if isinstance(stance, Stance):
            found += 1
            assert oracle.reach(fruit).reachable, fruit.name
    assert found >= 2


def test_a_rare_basin_that_an_episode_found_is_found(robot):
    """Shelf seed 1045: an episode's fast search (from base (1.387, -0.195), its random IK
    seed) found a valid stance for orange_0_0_1 while the oracle, with 4 random arm seeds per
    axis, called it unreachable ("pre-grasp configuration in collision", search complete)."""
    scene = generators.generate("shelf", 1045)
    fruit = next(f for f in scene.fruit if f.name == "orange_0_0_1")
    out = ReachOracle(robot, scene, seed=1045).reach(fruit)
    assert out.reachable, out.why
    assert out.why["level"] == reach_verdict.LEVEL_NAMES[4]


def test_same_answers_twice_and_budget_in_ik_solves(robot, trellis):
    scene, _ = trellis
    fruit = [f for f in ripe_fruit(scene) if f.name in ("tomato_0_3", "tomato_1_7")]
    first = [ReachOracle(robot, scene, 100, max_ik_solves=600).reach(f).as_dict() for f in fruit]
    again = [ReachOracle(robot, scene, 100, max_ik_solves=600).reach(f).as_dict() for f in fruit]
    assert first == again
    assert [r["reachable"] for r in first] == [False, True]
    assert first[0]["why"]["search"] == "budget exhausted"
    assert 0 < first[0]["why"]["ik_solves"] <= 600


def test_batched_reasons_are_check_candidates(robot, toy, toy_oracle):
    """The reasons the oracle counts for tests it runs on batches itself are the ones
    check_candidate gives."""
    ik, checker = toy_oracle.ik, toy_oracle.checker
    fruit = toy.fruit[0]
    contact = np.array(fruit.pos) - np.array([0.04, 0.0, 0.0])
    axis = np.array([1.0, 0.0, 0.0])

    def why(q):
        return reason_class(
            check_candidate(ik, q, contact, axis, checker, toy_oracle.planner.base.base_ok)[1]
        )

    assert why(robot.configuration(10.0, 0.0, 0.0)) == reach_verdict.OFF_FLOOR
    inside = robot.configuration(0.0, 1.6, 0.0, robot.reach_arm_q)  # arm reaching into the crate
    assert not checker.valid(inside[None])[0]
    assert why(inside) == reach_verdict.IN_COLLISION
