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
