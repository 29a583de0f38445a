"""Base paths on the floor grid: connected start to goal, collision-free under the whole-body
sphere model at a fine step, never off the floor, and no longer than needed."""

import numpy as np
import pytest

from picksim.planner.pick.base_path import BasePlanner
from picksim.planner.pick.pick_planner import PickPlanner
from picksim.robots import parts
from picksim.robots.robot import HOME_ARM_Q
from picksim.scenes import generators
from picksim.scenes.model import Fruit


@pytest.fixture(scope="module")
def setting(robot):
    scene = generators.generate("orchard", 0)
    planner = PickPlanner(robot, scene, "de-astar", 0)
    return scene, planner, planner.whole_body_checker(list(scene.fruit), None)


def test_path_is_valid_and_ends_exactly(robot, setting):
    scene, planner, checker = setting
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    goal = np.array([4.0, 1.4, 1.2])
    plan = planner.base.plan(q, goal, checker)
    assert plan.solved, plan.reason
    wp = plan.waypoints
    np.testing.assert_allclose(wp[0], q[:3])
    np.testing.assert_allclose(wp[-1, :2], goal[:2])
    assert abs((wp[-1, 2] - goal[2] + np.pi) % (2 * np.pi) - np.pi) < 1e-9
    full = np.tile(q, (len(wp), 1))
    full[:, :3] = wp
    assert checker.edges_valid(full[:-1], full[1:], 0.005).all()
    f = scene.floor
    assert np.all((wp[:, 0] >= f.xmin) & (wp[:, 0] <= f.xmax))
    # along the open aisle the shortcut path is close to the straight line
    straight = np.linalg.norm(goal[:2] - q[:2])
    assert plan.stats.lengths["shortcut"] <= 1.05 * straight


@pytest.mark.parametrize("goal", [(4.0, 1.4, 1.2), (1.9, 1.5, -0.4), (-1.2, 1.6, 2.8)])
def test_a_drive_whose_straight_move_is_free_is_one_segment(robot, setting, goal):
    """No corner where none is needed (the base slows down at every one): the escape
    segments out of the start and into the goal are shortcut too when the straight move,
    the yaw blended along it, is free."""
    scene, planner, checker = setting
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    g = q.copy()
    g[:3] = goal
    assert checker.edges_valid(q[None], g[None], 0.005)[0]  # the straight move is free here
    plan = planner.base.plan(q, np.asarray(goal), checker)
    assert plan.solved, plan.reason
    assert len(plan.waypoints) == 2, plan.waypoints


def test_around_a_tree_row_and_distance_field_agree(robot, setting):
    scene, planner, checker = setting
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    goal = np.array([0.8, -1.0, 0.0])  # the far side of the first row
    plan = planner.base.plan(q, goal, checker)
    assert plan.solved, plan.reason
    driven = plan.stats.lengths["shortcut"]
    assert driven > 1.3 * np.linalg.norm(goal[:2] - q[:2])  # it had to go round
    field = planner.base.distance_field(q[:2])
    assert field(goal[None, :2])[0] == pytest.approx(plan.stats.lengths["search"], rel=0.1)


def test_goal_inside_a_trunk_is_no_path(robot, setting):
    scene, planner, checker = setting
    trunk = next(p for p in scene.primitives if p.kind == "trunk")
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    plan = planner.base.plan(q, np.array([trunk.pos[0], trunk.pos[1], 0.0]), checker)
    assert not plan.solved and plan.reason


def test_base_ok_is_the_floor(setting):
    scene, _, _ = setting
    bp = BasePlanner(scene, HOME_ARM_Q)
    f = scene.floor
    assert bp.base_ok(np.array([f.xmin + 0.1, f.ymin + 0.1]))
    assert not bp.base_ok(np.array([f.xmax + 0.1, 0.0]))


def _fallen_fruit(scene, q, gap: float, radius: float = 0.04) -> Fruit:
    """A fruit lying on the floor `gap` in front of the chassis' front face (base pose q)."""
    hx = parts.BASE_GEOMS[0].size[0]
    c, s = np.cos(q[2]), np.sin(q[2])
    d = hx + gap + radius
    at = (float(q[0] + c * d), float(q[1] + s * d), radius)
    return Fruit("fallen", at, radius, at, 1.0)


def test_base_leaves_a_fruit_that_rolled_against_it(robot, setting):
    """A fruit that fell after a failed pick and came to rest against the chassis, inside the
    footprint margin (seed 35: every later fruit was 'unreachable'): the base backs away."""
    scene, planner, _ = setting
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    fruit = _fallen_fruit(scene, q, gap=0.001)
    checker = planner.whole_body_checker([fruit], None)
    assert not checker.valid(q[None])[0]  # inside the margin
    plan = planner.base.plan(q, np.array([0.8, scene.base_start.y, 0.0]), checker)  # past it
    assert plan.solved, plan.reason
    full = np.tile(q, (len(plan.waypoints), 1))
    full[:, :3] = plan.waypoints
    # the first move takes the chassis away from the fruit, then everything is clear
    c = checker.footprint.clearance_poses(np.linspace(full[0], full[1], 50))
    first_clear = int(np.argmax(c >= 0))
    assert first_clear > 0 and np.all(np.diff(c[: first_clear + 1]) >= -1e-9)
    assert np.all(c[first_clear:] >= 0)
    assert checker.edges_valid(full[1:-1], full[2:], 0.005).all()


def test_escape_never_drives_into_the_fruit(robot, setting):
    scene, planner, _ = setting
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.0)
    checker = planner.whole_body_checker([_fallen_fruit(scene, q, gap=0.001)], None)
    ahead, back = q.copy(), q.copy()
    ahead[0] += 0.2
    back[0] -= 0.2
    assert not checker.escape_valid(q[None], ahead[None], 0.01)[0]
    assert checker.escape_valid(q[None], back[None], 0.01)[0]
    # a fruit deep under the chassis is no start to escape from
    deep = planner.whole_body_checker([_fallen_fruit(scene, q, gap=-0.05)], None)
    assert not deep.escape_valid(q[None], back[None], 0.01)[0]


def test_the_base_drives_the_yaws_its_shortcut_checked(robot):
    """Trellis seed 2001: the shortcut checked its segments at the yaws blended over the grid
    path, then the path was re-blended over the shortcut's length and failed its final check
    (segment 3/6): the oracle called tomato_0_1 unreachable while an episode, coming from
    elsewhere, picked it."""
    scene = generators.generate("trellis", 2001)
    planner = PickPlanner(robot, scene, "de-astar", 2001)
    tomato = next(f for f in scene.fruit if f.name == "tomato_0_1")
    checker = planner.whole_body_checker([tomato], None)
    b = scene.base_start
    q = robot.configuration(b.x, b.y, b.yaw)
    plan = planner.base.plan(q, np.array([1.6002, -0.4133, 2.8502]), checker)
    assert plan.solved, plan.reason
    full = np.tile(q, (len(plan.waypoints), 1))
    full[:, :3] = plan.waypoints
    assert checker.edges_valid(full[:-1], full[1:], 0.005).all()


def test_a_goal_where_the_base_stands_needs_no_plan(robot, setting):
    scene, planner, checker = setting
    q = robot.configuration(scene.base_start.x, scene.base_start.y, 0.3)
    plan = planner.base.plan(q, q[:3] + 1e-4, checker)
    assert plan.solved and len(plan.waypoints) == 1
    np.testing.assert_allclose(plan.waypoints[0], q[:3])


def test_a_stance_between_a_tree_and_a_fallen_fruit_can_still_drive_away(robot):
    """Orchard seed 7113: the base stood at a tree with a fruit that had bounced out of the
    bin lying 0.3 m from its side; the fruit's grown disc left none of the 64 free grid cells
    nearest the base reachable in a straight line, and every later stance failed ("no free
    floor reachable in a straight line from the start", 7 fruit unpicked)."""
    scene = generators.generate("orchard", 7113)
    planner = PickPlanner(robot, scene, "de-astar", 7113)
    fallen = Fruit("fallen", (3.5834, 3.5506, 0.0366), 0.0368, (3.5834, 3.5506, 0.5), 10.0)
    hanging = [*(f for f in scene.fruit if f.name != "apple_1_3_1"), fallen]
    checker = planner.whole_body_checker(hanging, None)
    q = robot.configuration(3.9234, 3.0580, 0.2765)
    assert checker.valid(q[None])[0]
    plan = planner.base.plan(q, np.array([3.64, 0.84, -2.44]), checker)  # the next row
    assert plan.solved, plan.reason
    full = np.tile(q, (len(plan.waypoints), 1))
    full[:, :3] = plan.waypoints
    assert checker.edges_valid(full[:-1], full[1:], 0.005).all()


def test_a_base_walled_in_by_a_fallen_fruits_disc_drives_out_past_the_fruit(robot):
    """Orchard seed 10717 at sway 0.04: a fruit let go at the retreat rolled to 0.57 m of the
    base, which stood between two trees; the fruit's disc on the grid (the footprint's circle)
    closed the only way out, and every drive failed "the goal is not reachable from the
    start" (7 fruit called unreachable). The chassis box passes the fruit: the grid without
    the disc finds the way, and the whole-body check (the fruit in it) vouches for it."""
    scene = generators.generate("orchard", 10717)
    planner = PickPlanner(robot, scene, "de-astar", 10717)
    picked = {"apple_1_2_0", "apple_1_0_0", "apple_1_1_1", "apple_1_0_1", "apple_0_0_0",
              "apple_1_3_0", "apple_1_1_0", "apple_1_3_1", "apple_1_2_1"}  # fmt: skip
    fallen = Fruit("fallen", (4.2254, 4.0153, 0.0423), 0.0425, (4.2254, 4.0153, 0.5), 10.0)
    hanging = [*(f for f in scene.fruit if f.name not in picked), fallen]
    checker = planner.whole_body_checker(hanging, None)
    q = robot.configuration(4.093, 3.46, -0.171)
    assert checker.valid(q[None])[0]
    goal = np.array([3.64, 0.84, -2.44])  # the other row
    walled = planner.base._plan(q, goal, checker, True)
    assert not walled.solved and "not reachable from the start" in walled.reason
    plan = planner.base.plan(q, goal, checker)
    assert plan.solved, plan.reason
    full = np.tile(q, (len(plan.waypoints), 1))
    full[:, :3] = plan.waypoints
    assert checker.edges_valid(full[:-1], full[1:], 0.005).all()
    gap = np.linalg.norm(plan.waypoints[:, :2] - np.array(fallen.pos[:2]), axis=1).min()
    assert gap < parts.footprint_radius()  # it went past the fruit, inside the disc
