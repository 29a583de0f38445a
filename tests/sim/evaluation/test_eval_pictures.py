"""report.md's pictures: one per scene (its first seed), one snapshot per failure reason from
the recordings, a line for each reason without one; without GL a line saying why, and the
report is written all the same."""

import json

import numpy as np
import pytest
from matplotlib import image as mpimg

from picksim.scenes import generators
from picksim.sim.evaluation.eval_pictures import (
    NO_RECORDING,
    snapshot_qpos,
    write_pictures,
)
from picksim.sim.evaluation.eval_report import render_report
from picksim.sim.evaluation.failure_moment import failure_moment
from picksim.sim.recording.recording_reader import Recording
from picksim.sim.render import renderer as renderer_module
from picksim.sim.render.gl import RenderUnavailable
from picksim.sim.world import build_world
from tests.sim.evaluation.recording_fixture import joints_at, write_recording
from tests.sim.render.render_helpers import require_gl

SETTINGS = {"settings": {"scenes": ["orchard", "shelf"], "seeds": "0:4", "planners": ["de-astar"],
                         "sways": [0.0], "fruits": None}}  # fmt: skip


def _fruit(name, stage, reason, picked=False):
    return {"name": name, "picked": picked, "stage": stage, "reason": reason}


@pytest.fixture(scope="module")
def rows(robot, tmp_path_factory):
    """An orchard episode with a recording and two failures logged, one whose failure is not in
    it, a shelf episode without a recording, and an episode error."""
    world = build_world(generators.generate("orchard", 2), robot)
    a, b, c = (f.name for f in world.scene.fruit[:3])
    folder = tmp_path_factory.mktemp("eval")
    rrd = folder / "recordings" / "orchard__seed2.rrd"
    rrd.parent.mkdir()
    write_recording(world, rrd, [
        (0.30, f"{a}: failed at pregrasp: arm planning failed (no path: budget)"),
        (0.90, f"{b}: first contact at 0.70 s: wrist_3_link touched branch_1"),
        (1.00, f"{b}: failed at home: robot touched branch_1"),
    ])  # fmt: skip
    fruit = [
        _fruit(a, "pregrasp", "arm planning failed (no path: budget)"),
        _fruit(b, "home", "robot touched branch_1"),
        _fruit(c, "stance", "unreachable: no collision-free stance (12 stances tried)"),
        _fruit(c, "done", "", picked=True),
    ]
    ok = {"status": "ok", "error": "", "planner": "de-astar"}
    return [
        {**ok, "scene": "orchard", "seed": 3, "recording": "", "fruit": "[]"},
        {**ok, "scene": "orchard", "seed": 2, "recording": str(rrd), "fruit": json.dumps(fruit)},
        {**ok, "scene": "shelf", "seed": 1, "recording": "",
         "fruit": json.dumps([_fruit("x", "pregrasp", "fruit did not land in the bin")])},
        {"status": "error", "error": "RuntimeError: boom (x.py:1)", "planner": "de-astar",
         "scene": "shelf", "seed": 0, "recording": "", "fruit": ""},
    ]  # fmt: skip


def test_pictures_per_scene_and_per_failure_reason(rows, tmp_path):
    require_gl()
    pictures = write_pictures(rows, tmp_path)
    pngs = sorted(p.name for p in tmp_path.glob("*.png"))
    assert pngs == [
        "failure_01_arm-planning-failed.png",
        "failure_02_robot-touched-an-obstacle.png",
        "scene_orchard_seed2.png",  # the first seed of each scene, once
        "scene_shelf_seed0.png",
    ]
    scenes = "\n".join(pictures.scenes)
    assert "![orchard seed 2](scene_orchard_seed2.png)" in scenes
    assert "![shelf seed 0](scene_shelf_seed0.png)" in scenes
    failures = "\n".join(pictures.failures)
    assert "](failure_01_arm-planning-failed.png)" in failures
    assert "at t = 0.30 s (joints as logged at 0.28 s)" in failures
    assert "](failure_02_robot-touched-an-obstacle.png)" in failures
    assert "at t = 0.70 s" in failures  # a touch: its first contact
    assert "- fruit did not land in the bin: " + NO_RECORDING in failures
    assert "- episode error: RuntimeError: episode errors keep no recording" in failures
    assert "the recording does not log this failure" in failures  # the unreachable one
    for name in pngs:
        image = mpimg.imread(tmp_path / name)
        assert image[..., :3].mean() > 100 / 255  # lit
    report = render_report([], SETTINGS, [], pictures)
    assert report.index("## Scenes") < report.index("## Success and contacts")
    assert report.index("## Failure reasons") < report.index("### Snapshots")
    assert "](failure_02_robot-touched-an-obstacle.png)" in report


def test_snapshot_state_is_the_logged_one(rows, robot):
    world = build_world(generators.generate("orchard", 2), robot)
    rec = Recording(rows[1]["recording"])
    a = world.scene.fruit[0].name
    record = _fruit(a, "pregrasp", "arm planning failed (no path: budget)")
    moment = failure_moment(rec, record, list(world.robot.joint_names),
                            [f.name for f in world.scene.fruit])  # fmt: skip
    qpos = snapshot_qpos(world, moment)
    assert np.array_equal(qpos[world.qpos_adr], joints_at(world, 7))  # 0.28 s
    adr = int(world.model.joint(f"fruit/{a}").qposadr[0])
    assert qpos[adr + 2] == pytest.approx(moment.fruit[a][0][2])


def test_without_gl_the_report_says_pictures_were_skipped(rows, tmp_path, monkeypatch):
    def unavailable(width, height):
        raise RenderUnavailable("no OpenGL context (MUJOCO_GL=egl): no EGL device")

    monkeypatch.setattr(renderer_module, "make_context", unavailable)
    pictures = write_pictures(rows, tmp_path)
    assert pictures.scenes == [
        "Pictures skipped: no OpenGL context (MUJOCO_GL=egl): no EGL device."
    ]
    assert pictures.failures == [] and not list(tmp_path.iterdir())
    report = render_report([], SETTINGS, [], pictures)
    assert "## Scenes\n\nPictures skipped: no OpenGL context" in report
