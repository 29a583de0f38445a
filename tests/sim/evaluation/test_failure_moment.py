"""The moment of a failure read back from a recording: the time of the episode's failure line
(the first contact's for a touch), the joints and fruit logged at or just before it."""

import numpy as np
import pytest

from picksim.scenes import generators
from picksim.sim.evaluation.failure_moment import failure_moment, failure_time
from picksim.sim.recording.recording_reader import Recording
from picksim.sim.world import build_world
from tests.sim.evaluation.recording_fixture import fruit_z_at, joints_at, write_recording


@pytest.fixture(scope="module")
def world(robot):
    return build_world(generators.generate("orchard", 0), robot)


@pytest.fixture(scope="module")
def rec(world, tmp_path_factory):
    a, b = world.scene.fruit[0].name, world.scene.fruit[1].name
    path = tmp_path_factory.mktemp("rec") / "episode.rrd"
    write_recording(world, path, [
        (0.10, f"{b}: stance at base [0.0, 0.0, 0.0]"),
        (0.30, f"{a}: failed at pregrasp: arm planning failed (no path: budget)"),
        (0.90, f"{b}: first contact at 0.70 s: wrist_3_link touched branch_1"),
        (1.00, f"{b}: failed at home: robot touched branch_1"),
        (1.20, f"{a}: failed at pregrasp: arm planning failed (no path: budget)"),
    ])  # fmt: skip
    return Recording(path)


def _record(name, stage, reason):
    return {"name": name, "picked": False, "stage": stage, "reason": reason}


def test_failure_time_is_the_last_failure_line_or_the_first_contact(world, rec):
    a, b = world.scene.fruit[0].name, world.scene.fruit[1].name
    plan = _record(a, "pregrasp", "arm planning failed (no path: budget)")
    assert failure_time(rec, plan)[0] == pytest.approx(1.2)  # tried twice: the second try
    touch = _record(b, "home", "robot touched branch_1")
    t, line = failure_time(rec, touch)
    assert t == pytest.approx(0.7) and "first contact" in line
    assert (
        failure_time(rec, _record(a, "stance", "unreachable: no stance (3 stances tried)")) is None
    )


def test_moment_holds_the_joints_and_fruit_logged_then(world, rec):
    b = world.scene.fruit[1].name
    names = [f.name for f in world.scene.fruit]
    moment = failure_moment(rec, _record(b, "home", "robot touched branch_1"),
                            list(world.robot.joint_names), names)  # fmt: skip
    assert moment.time_s == pytest.approx(0.7)
    k = 17  # samples every 0.04 s: 0.68 s is the last one at or before 0.70 s
    assert moment.sample_time_s == pytest.approx(k * 0.04)
    assert np.array_equal(moment.q, joints_at(world, k))
    first = world.scene.fruit[0].name
    pos, quat = moment.fruit[first]
    assert pos[2] == pytest.approx(fruit_z_at(world, first, k), abs=1e-6)  # float32 in .rrd
    assert np.allclose(quat, [1, 0, 0, 0]) and set(moment.fruit) == set(names)


def test_no_moment_without_the_joints(world, rec):
    record = _record(world.scene.fruit[1].name, "home", "robot touched branch_1")
    assert failure_moment(rec, record, ["no_such_joint"], []) is None
