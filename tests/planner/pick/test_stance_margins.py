"""A stance must hold where the base really stops, and a base that stopped a few mm inside the
planning model's margin must be able to drive away.

Regression (orchard seed 2027): the base stopped 5 mm and 4 mrad off a stance whose folded arm
was free by less than that under the planning model; at the real pose every arm plan said
"start is in collision" and the base planner refused to leave, so 13 of 16 fruit failed."""

import numpy as np
import pytest

from picksim.planner.pick.pick_planner import PickPlanner
from picksim.planner.pick.stance import BASE_POSE_TOLERANCE, _check, base_pose_errors
from picksim.robots.robot import HOME_ARM_Q
from picksim.scenes.model import BasePose, FloorBounds, Primitive, Scene

GAP_M = 0.004
"""How far the folded arm is from the model's obstacle at the stance: less than a tracking error."""


def _scene(x: float, z: float) -> Scene:
    """Open floor; a board hanging at the folded arm's height, its near face at x."""
    board = Primitive("board", "box", (0.05, 0.6, 0.05), (x + 0.05, 0.0, z), kind="wall")
    return Scene(
        name="margins",
        generator="test",
        seed=0,
        params=(),
        floor=FloorBounds(-3.0, 3.0, -3.0, 3.0),
        base_start=BasePose(-2.0, 0.0, 0.0),
        primitives=(board,),
        fruit=(),
    )


@pytest.fixture(scope="module")
def tight(robot):
    """A board hanging 1 m ahead at the folded arm's height, and the base pose (facing it)
    where the folded arm is GAP_M (along x) short of touching it under the planning model."""
    import pinocchio as pin

    folded = robot.configuration(0.0, 0.0, 0.0, HOME_ARM_Q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, folded)
    z = float(max(data.oMf[f].translation[2] for f in range(len(robot.model.frames)))) - 0.1
    scene = _scene(1.0, z)
    planner = PickPlanner(robot, scene, "de-astar", 0)
    checker = planner.whole_body_checker([], None)
    free, hit = 0.0, 1.0  # base x: the folded arm clear / touching
    assert checker.valid(folded[None])[0]
    assert not checker.valid(robot.configuration(hit, 0.0, 0.0, HOME_ARM_Q)[None])[0]
    while hit - free > 1e-4:
        mid = (free + hit) / 2
        ok = checker.valid(robot.configuration(mid, 0.0, 0.0, HOME_ARM_Q)[None])[0]
        free, hit = (mid, hit) if ok else (free, mid)
    return scene, planner, robot.configuration(hit - GAP_M, 0.0, 0.0, HOME_ARM_Q)


def test_a_stance_free_by_less_than_the_tracking_error_is_refused(robot, tight):
    scene, planner, folded = tight
    checker = planner.whole_body_checker([], None)
    assert checker.valid(folded[None])[0]
    assert not checker.valid(base_pose_errors(folded)).all()
    why = _check(folded, robot, checker, planner.base.base_ok, None)
    assert "tracking error away" in why
    back = folded.copy()
    back[0] -= 2 * BASE_POSE_TOLERANCE[0]
    assert _check(back, robot, checker, planner.base.base_ok, None) == ""


def test_a_base_stopped_inside_the_margin_drives_away(robot, tight):
    scene, planner, folded = tight
    checker = planner.whole_body_checker([], None)
    stopped = folded.copy()
    stopped[0] += GAP_M + 0.004  # 4 mm inside the model: MuJoCo still has the arm clear
    assert not checker.valid(stopped[None])[0]
    plan = planner.base.plan(stopped, np.array([-1.5, 0.5, 0.0]), checker)
    assert plan.solved, plan.reason
    path = np.tile(stopped, (len(plan.waypoints), 1))
    path[:, :3] = plan.waypoints
    n = 50
    first = path[0] + np.linspace(0.0, 1.0, n)[:, None] * (path[1] - path[0])
    c = checker.arm_vs_world.clearance(first)
    inside = c < 0
    assert inside[0] and not inside[-1]
    k = int(np.argmin(inside))
    assert np.all(np.diff(c[: k + 1]) >= -1e-9)  # moved away, never closer
    assert checker.edges_valid(path[1:-1], path[2:], 0.01).all()


def test_a_base_deep_inside_an_obstacle_does_not_escape(robot, tight):
    scene, planner, folded = tight
    checker = planner.whole_body_checker([], None)
    deep = folded.copy()
    deep[0] += 0.06
    plan = planner.base.plan(deep, np.array([-1.5, 0.5, 0.0]), checker)
    assert not plan.solved
