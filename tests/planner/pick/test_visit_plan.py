"""The visit plan on orchard seeds nobody tuned on: every fruit once; where the plan has a
fruit share the stance before it, the arm really reaches it from there under the stance
tests; the chosen order's estimated driving is at most nearest-first's over the same costs,
and the exact order's at most two-opt's."""

import numpy as np
import pytest

from picksim.planner.pick.pick_planner import PickPlanner
from picksim.planner.pick.stance import Stance
from picksim.planner.pick.visit_plan import plan_visits
from picksim.robots.robot import HOME_ARM_Q, load_robot
from picksim.scenes.generators import generate

SEED = 900


@pytest.fixture(scope="module")
def setup():
    robot = load_robot()
    scene = generate("orchard", SEED)
    fruit = sorted((f for f in scene.fruit if f.ripe), key=lambda f: f.name)[:6]
    b = scene.base_start
    return robot, scene, fruit, robot.configuration(b.x, b.y, b.yaw)


def test_plan_visits_every_fruit_and_its_shared_stances_hold(setup):
    robot, scene, fruit, q = setup
    hanging = list(scene.fruit)
    planner = PickPlanner(robot, scene, "de-astar", SEED)
    plan = plan_visits(planner, fruit, q, hanging, "two-opt", SEED)
    assert sorted(f.name for f in plan.fruit) == sorted(f.name for f in fruit)
    assert plan.drive_s <= plan.nearest_drive_s + 1e-9
    assert plan.stances, "seed 900's first six fruit include neighbours that share a stance"
    assert [n for g in plan.groups for n in g] == [f.name for f in plan.fruit]
    by_name = {f.name: f for f in fruit}
    for group in plan.groups:
        if len(group) == 1:
            assert group[0] not in plan.stances
            continue
        folded = plan.stances[group[0]].q_pregrasp.copy()
        folded[robot.arm_slice] = HOME_ARM_Q
        for name in group[1:]:
            found = planner.stay_stance(by_name[name], folded, hanging,
                                        np.random.default_rng(0), drive=False)  # fmt: skip
            assert isinstance(found, Stance), (group, name, found)
            assert np.array_equal(found.q_pregrasp[:3], folded[:3])  # the base does not move
    best = plan_visits(PickPlanner(robot, scene, "de-astar", SEED), fruit, q, hanging, "exact",
                       SEED)  # fmt: skip
    assert best.drive_s <= plan.drive_s + 1e-9


def test_a_share_whose_arm_time_exceeds_the_drive_it_saves_is_declined():
    """Orchard seed 9542: from apple_0_1_0's stance the arm reaches apple_0_0_0 too, but only
    round the tree (the episode that shared it ran arm paths of 12.6 and 18.9 rad, 4.9 and
    5.8 s): the plan, which times the arm's planned path from home to each pre-grasp
    (`arm_seconds`), declines that share, and counts what it declines."""
    from picksim.planner.pick import visit_plan

    robot = load_robot()
    scene = generate("orchard", 9542)
    b = scene.base_start
    q = robot.configuration(b.x, b.y, b.yaw)
    fruit = [f for f in scene.fruit if f.ripe]
    declined = []
    real = visit_plan._decline_slow_shares

    def spy(planner, have, stances, stays, share, *args):
        before = share.copy()
        n = real(planner, have, stances, stays, share, *args)
        declined.extend((have[i].name, have[j].name) for i, j in zip(*np.nonzero(before & ~share)))
        return n

    visit_plan._decline_slow_shares = spy
    try:
        plan = plan_visits(PickPlanner(robot, scene, "de-astar", 9542), fruit, q,
                           list(scene.fruit), "exact", 9542)  # fmt: skip
    finally:
        visit_plan._decline_slow_shares = real
    assert plan.declined == len(declined) >= 1
    assert ("apple_0_1_0", "apple_0_0_0") in declined, declined
    assert not plan.same_group("apple_0_1_0", "apple_0_0_0")
    assert sorted(f.name for f in plan.fruit) == sorted(f.name for f in fruit)


def test_same_group_is_the_plan_s_grouping():
    from picksim.planner.pick.visit_plan import VisitPlan

    plan = VisitPlan([], [["a", "b"], ["c"]], {}, 0.0, 0.0, "exact", 0.0)
    assert plan.same_group("a", "b") and plan.same_group("b", "a")
    assert not plan.same_group("a", "c") and not plan.same_group(None, "a")


def test_a_stance_the_base_cannot_drive_to_is_not_planned_on():
    """Trellis seed 12300 (its first eight fruit by name, as `--fruits 8` takes them): the
    plan's stance search, without the drive test, put stances behind the row, on a strip of
    floor too narrow for the grid's footprint disc; their driving cost was infinite, the
    tour's estimate inf, and `picksim eval` crashed writing it. Every stance planned on now
    has a driving distance from the start, and the estimate is finite."""
    robot = load_robot()
    scene = generate("trellis", 12300)
    b = scene.base_start
    q = robot.configuration(b.x, b.y, b.yaw)
    fruit = sorted((f for f in scene.fruit if f.ripe), key=lambda f: f.name)[:8]
    planner = PickPlanner(robot, scene, "de-astar", 12300)
    plan = plan_visits(planner, fruit, q, list(scene.fruit), "exact", 12300)
    assert sorted(f.name for f in plan.fruit) == sorted(f.name for f in fruit)
    assert np.isfinite(plan.drive_s) and np.isfinite(plan.nearest_drive_s), plan
    field = planner.base.distance_field(q[:2])
    for stance in plan.stances.values():
        assert np.isfinite(field(stance.q_pregrasp[None, :2])[0])
    assert plan.groups, "trellis 12300's first eight fruit have stances"
