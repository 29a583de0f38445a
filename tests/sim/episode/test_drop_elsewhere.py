"""A drop with no arm path where the base stands (a low branch over the bin: orchard seed 8949's
apple_0_3_1 at session 9) is made elsewhere: the base carries the fruit, arm at home, to a pose
where the drop is planned, and the fruit lands in the bin with no robot contact in MuJoCo. The
drive is checked with the fruit in the cup: the whole-body checker with a payload refuses a
configuration where only the fruit touches an obstacle."""

import json

import numpy as np
import pinocchio as pin
import pytest

from picksim.planner.arm.problem import PlanResult
from picksim.planner.budget import Status
from picksim.planner.pick.pick_planner import Payload, PickPlanner
from picksim.scenes import generators
from picksim.scenes.model import Fruit
from picksim.sim.episode import pick_episode
from picksim.sim.evaluation.episode_job import run_pick

SEED = 902


@pytest.fixture(scope="module")
def refused_run():
    """Orchard 902, two fruit, with every drop path from the first drop's base pose refused."""
    real = PickPlanner.arm_path
    refused: list[np.ndarray] = []
    events: list[str] = []

    def arm_path(self, q, goal, hanging, target, payload=None, effort=1):
        to_drop = payload is not None and np.max(np.abs(np.asarray(goal) - self.home)) > 1e-6
        if to_drop and not refused:
            refused.append(np.array(q[:3]))
        if to_drop and np.max(np.abs(q[:3] - refused[0])) < 0.05:
            return PlanResult.failed(Status.BUDGET_EXHAUSTED, "refused by the test", 6)
        return real(self, q, goal, hanging, target, payload, effort)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(PickPlanner, "arm_path", arm_path)
        mp.setattr(
            pick_episode.PickEpisode,
            "_event",
            lambda self, text, level="INFO": events.append(text),
        )
        metrics = run_pick("orchard", SEED, "de-astar", 2)
    return metrics, refused, events


def test_a_drop_refused_at_the_stance_is_made_elsewhere(refused_run):
    m, refused, events = refused_run
    assert refused, "no drop was planned"
    moved = [e for e in events if "carrying the fruit to a drop at base" in e]
    assert len(moved) >= 1, events
    # the base went somewhere else to drop, and the drop there was planned and executed
    at = np.array(json.loads(moved[0].rsplit("base ", 1)[1]))  # the event's [x, y, yaw]
    assert np.max(np.abs(at - refused[0])) >= 0.05
    assert any(e.startswith("drop elsewhere: arm path") for e in events)
    # MuJoCo judges: both fruit in the bin, no robot contact, no stop
    assert m["fruits_picked"] == m["fruits_reachable"] == 2, [f["reason"] for f in m["fruit"]]
    assert m["robot_obstacle_contacts"] == 0 and m["contact_stops"] == 0
    assert m["base_drives"] >= 2 + len(moved) - 1


def test_whole_body_checker_with_a_payload_checks_the_fruit_in_the_cup(robot):
    scene = generators.generate("orchard", SEED)
    planner = PickPlanner(robot, scene, "de-astar", 0)
    s = scene.base_start
    q = robot.configuration(s.x, s.y, s.yaw, planner.home)
    payload = Payload((0.0, 0.0, 0.165), 0.04)  # a fruit in the cup, centre in the tool frame
    tool = robot.frame_id("tool")
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    fruit_at = data.oMf[tool].act(np.array(payload.center) + [0.0, 0.0, 0.03])
    # a small fruit hanging inside the held one, past the cup: only the payload touches it
    at = tuple(float(x) for x in fruit_at)
    probe = Fruit("probe", at, 0.005, at, 10.0)
    bare = planner.whole_body_checker([probe], None)
    held = planner.whole_body_checker([probe], None, payload)
    assert bare.valid(q[None])[0]
    assert not held.valid(q[None])[0]
    # and away from it the held fruit is free
    up = (at[0], at[1], at[2] + 1.0)
    far = Fruit("probe", up, 0.005, up, 10.0)
    assert planner.whole_body_checker([far], None, payload).valid(q[None])[0]


def test_a_drop_is_planned_from_the_way_back_when_home_with_the_fruit_is_in_the_way(monkeypatch):
    """No path to the drop from where the pull ended, and home, with the fruit in the cup, in
    collision (orchard 10725, sway 0.04, apple_0_2_1: the fruit was let go there, short of the
    bin): the drop is planned again from where the arm backed out to, on the retry budget,
    and the fruit lands in the bin."""
    real = PickPlanner.arm_path
    refused: list[str] = []
    events: list[str] = []

    def arm_path(self, q, goal, hanging, target, payload=None, effort=1):
        home = np.max(np.abs(np.asarray(goal) - self.home)) < 1e-6
        if payload is not None and not home and effort == 1 and "home" not in refused:
            refused.append("drop")  # every drop from where the pull ended
            return PlanResult.failed(Status.BUDGET_EXHAUSTED, "refused by the test", 6)
        if payload is not None and home and "home" not in refused:
            refused.append("home")
            return PlanResult.failed(Status.BAD_INPUT, "goal is in collision", 6)
        return real(self, q, goal, hanging, target, payload, effort)

    monkeypatch.setattr(PickPlanner, "arm_path", arm_path)
    monkeypatch.setattr(pick_episode.PickEpisode, "_event",
                        lambda self, text, level="INFO": events.append(text))  # fmt: skip
    m = run_pick("orchard", SEED, "de-astar", 2)
    assert refused[-1] == "home" and set(refused[:-1]) == {"drop"}, refused
    assert any("the drop is planned from here" in e for e in events), events
    assert any(e.startswith("drop from the way back: arm path") for e in events), events
    assert m["fruits_picked"] == m["fruits_reachable"] == 2, [f["reason"] for f in m["fruit"]]
    assert m["robot_obstacle_contacts"] == 0
