"""Where a released fruit falls is clear of the world: the drop never lets go over a branch or a
leaf (orchard seeds 9232 and 9245: three fruit struck a leaf under the cup and bounced over the
bin's back wall). Judged with coal's distances between the falling fruit and every primitive;
the clearance function against coal on random points of a scene."""

import coal
import numpy as np
import pinocchio as pin
import pytest

from picksim.planner.collision.coal_reference import coal_shape
from picksim.planner.collision.environment import (
    environment_from_primitives,
    points_clearance,
    quat_to_matrix,
)
from picksim.planner.pick import drop
from picksim.planner.pick.pick_planner import Payload, PickPlanner
from picksim.robots import parts
from picksim.scenes import generators

SEED = 9245
BASE = (2.59, 2.853, np.pi)  # the stance where apple_1_1_0 bounced off a leaf


def _coal_distance(center: np.ndarray, radius: float, primitive) -> float:
    ball = coal.Sphere(radius)
    here = coal.Transform3s(np.eye(3), np.asarray(center, float))
    there = coal.Transform3s(quat_to_matrix(primitive.quat), np.asarray(primitive.pos, float))
    return coal.distance(ball, here, coal_shape(primitive), there, coal.DistanceRequest(),
                         coal.DistanceResult())  # fmt: skip


def test_points_clearance_matches_coal():
    scene = generators.generate("orchard", SEED)
    env = environment_from_primitives(scene.primitives)
    rng = np.random.default_rng(3)
    pts = rng.uniform([1.5, 1.5, 0.2], [4.5, 4.5, 2.0], (60, 3))
    got = points_clearance(pts, env)
    ref = np.array([min(_coal_distance(p, 1e-4, s) for s in scene.primitives) for p in pts])
    outside = ref > 1e-3  # coal's penetration depths inside a shape are not signed distances
    assert outside.sum() >= 40
    np.testing.assert_allclose(got[outside], ref[outside] + 1e-4, atol=1e-6)
    assert np.all(got[~outside] < 2e-3)


def _fall_clearance(robot, scene, q, arm, fruit) -> tuple[float, str]:
    """coal's smallest distance from the released fruit, all along its fall, to the scene."""
    full = q.copy()
    full[robot.arm_slice] = arm
    tcp = robot.tcp_pose(full).translation
    center, half = parts.bin_inner_box()
    zs = np.arange(tcp[2] - fruit.radius - 0.002, center[2] + half[2] + fruit.radius, -0.005)
    return min(
        (_coal_distance((tcp[0], tcp[1], z), fruit.radius, p), p.name)
        for p in scene.primitives
        for z in zs
    )


@pytest.mark.parametrize("check_fall", [True, False])
def test_a_drop_lets_go_only_where_the_fall_is_clear(robot, monkeypatch, check_fall):
    scene = generators.generate("orchard", SEED)
    planner = PickPlanner(robot, scene, "de-astar", SEED)
    fruit = next(f for f in scene.fruit if f.name == "apple_1_1_0")
    hanging = [f for f in scene.fruit if f.name != fruit.name]
    q = robot.configuration(*BASE, planner.home)
    payload = Payload((0.0, 0.0, 0.165), fruit.radius)
    if not check_fall:  # as it was: only the arm was kept out of the fall
        monkeypatch.setattr(drop, "fall_clear", lambda *args: True)
    arm = planner.drop_configuration(q, hanging, fruit, np.random.default_rng(0), payload)
    if check_fall:  # under this canopy there is no clear fall: the episode drops elsewhere
        assert arm is None or _fall_clearance(robot, scene, q, arm, fruit)[0] > 0.0
    else:  # the case the check exists for: the fruit would strike the canopy
        assert arm is not None
        gap, what = _fall_clearance(robot, scene, q, arm, fruit)
        assert gap < 0.0, (gap, what)


def test_a_drop_over_a_clear_bin_is_still_found(robot):
    scene = generators.generate("orchard", SEED)
    planner = PickPlanner(robot, scene, "de-astar", SEED)
    fruit = next(f for f in scene.fruit if f.name == "apple_1_1_0")
    start = scene.base_start
    q = robot.configuration(start.x, start.y, start.yaw, planner.home)
    payload = Payload((0.0, 0.0, 0.165), fruit.radius)
    arm = planner.drop_configuration(q, list(scene.fruit), fruit, np.random.default_rng(0), payload)
    assert arm is not None
    assert _fall_clearance(robot, scene, q, arm, fruit)[0] > 0.0


def test_the_way_back_with_the_fruit_held_lifts_it_clear_of_its_board(robot):
    """Shelf oranges hang 1 mm over their boards: a stance's approach line, run back with the
    fruit in the cup (pull, retreat), must not bring the fruit closer and must end 1 cm clear
    (coal's distances, the fruit where the cup holds it); the same line run the other way (the
    fruit drawn down onto its board) is refused."""
    scene = generators.generate("shelf", 9305)
    planner = PickPlanner(robot, scene, "de-astar", 9305)
    fruit = next(f for f in scene.fruit if f.name == "orange_0_0_0")
    start = scene.base_start
    q = robot.configuration(start.x, start.y, start.yaw, planner.home)
    stance = planner.plan_stance(fruit, q, list(scene.fruit), np.random.default_rng(0))
    line = stance.approach
    assert planner.way_back_clear(line, fruit, list(scene.fruit))
    assert not planner.way_back_clear(line[::-1], fruit, list(scene.fruit))
    center = np.asarray(planner.held_payload(fruit).center)
    data = robot.model.createData()
    gaps = []
    for qk in line:
        pin.framesForwardKinematics(robot.model, data, qk)
        at = data.oMf[robot.frame_id("tool")].act(center)
        gaps.append(min(_coal_distance(at, fruit.radius, p) for p in scene.primitives))
    assert gaps[-1] < 0.002  # it hangs that close to its board
    assert gaps[0] >= 0.01 - 1e-4 and min(gaps) >= gaps[-1] - 2e-4


def test_a_drop_is_taken_at_the_turns_nearest_where_the_arm_is(robot):
    """The drop pose's joints are the 2 pi equivalents nearest the arm's (the same placement,
    the least travel): the arm here with its shoulder lift and wrist 1 a turn off home (one
    placement with home) is not sent a turn back round to drop."""
    scene = generators.generate("orchard", SEED)
    planner = PickPlanner(robot, scene, "de-astar", SEED)
    fruit = next(f for f in scene.fruit if f.name == "apple_1_1_0")
    start = scene.base_start
    here = planner.home + 2 * np.pi * np.array([0, 1, 0, 1, 0, 0])
    q = robot.configuration(start.x, start.y, start.yaw, here)
    payload = Payload((0.0, 0.0, 0.165), fruit.radius)
    rng = np.random.default_rng(0)
    arm = planner.drop_configuration(q, list(scene.fruit), fruit, rng, payload)
    assert arm is not None
    assert np.all(np.abs(arm - here)[robot.turnable] <= np.pi), np.round(arm - here, 2)
