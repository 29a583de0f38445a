"""The picking episode: fruit end up in the bin, the recording holds the episode, seeds repeat,
unreachable fruit are recorded and skipped."""

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from picksim.robots import parts
from picksim.scenes import generators
from picksim.scenes.model import Fruit
from picksim.sim.cli.main import main
from picksim.sim.evaluation.episode_metrics import TIMING_KEYS
from picksim.sim.recording.recording_reader import Recording

SMALL = ["--scene", "orchard", "--seed", "0"]


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """One recorded episode on a one-row, two-tree orchard (module-wide: it takes seconds)."""
    from picksim.robots.robot import load_robot
    from picksim.sim.episode.pick_episode import PickEpisode
    from picksim.sim.recording.recording import EpisodeRecorder
    from picksim.sim.world import build_world

    out = tmp_path_factory.mktemp("pick")
    scene = generators.generate("orchard", 0, rows=1, trees_per_row=2)
    world = build_world(scene, load_robot())
    recorder = EpisodeRecorder(world, out / "episode.rrd")
    episode = PickEpisode(world, "de-astar", 0, recorder)
    episode.run()
    recorder.close()
    return episode, Recording(out / "episode.rrd")


def _in_bin(episode, name: str) -> bool:
    model, data = episode.world.model, episode.data
    center, half = parts.bin_inner_box()
    base = model.body("mobile_base").id
    body = model.body(f"fruit/{name}").id
    local = data.xmat[base].reshape(3, 3).T @ (data.xpos[body] - data.xpos[base])
    return bool(np.all(np.abs(local - np.array(center)) <= np.array(half) + 1e-3))


def test_a_fruit_ends_in_the_bin_without_contacts(small_run):
    episode, _ = small_run
    picked = [o for o in episode.outcomes if o.picked]
    assert picked, [(o.name, o.reason) for o in episode.outcomes]
    for o in picked:
        assert _in_bin(episode, o.name)
        assert o.peak_stem_force_n > o.detach_force_n  # the stem broke under a real pull
        assert o.contacts == 0
    for o in episode.outcomes:
        if not o.picked:
            assert o.reason  # every failure says why
    assert episode.contacts.total.steps_in_contact == sum(o.contacts for o in episode.outcomes)


def test_a_fruit_that_leaves_the_bin_later_is_not_picked(small_run):
    """The verdict is where the fruit lies at the end of the episode (one that bounced or
    was knocked out after its release was counted picked before)."""
    episode, _ = small_run
    first = next(o for o in episode.outcomes if o.picked)
    joint = episode.world.model.joint(f"fruit/{first.name}")
    adr = joint.qposadr[0]
    saved = episode.data.qpos.copy(), [dataclasses.replace(o) for o in episode.outcomes]
    try:
        episode.data.qpos[adr : adr + 3] += (0.0, 0.0, -5.0)  # under the floor, out of the bin
        mujoco.mj_forward(episode.world.model, episode.data)
        episode._still_in_bin()
        after = next(o for o in episode.outcomes if o.name == first.name)
        assert not after.picked and "fell out of the bin" in after.reason
        assert all(o.picked == s.picked for o, s in zip(episode.outcomes, saved[1], strict=True)
                   if o.name != first.name)  # fmt: skip
    finally:
        episode.data.qpos[:] = saved[0]
        episode.outcomes[:] = saved[1]
        episode.in_bin.add(first.name)
        mujoco.mj_forward(episode.world.model, episode.data)


def test_recording_holds_poses_plans_and_events(small_run):
    episode, rec = small_run
    t = rec.times("robot/wrist_3_link")
    assert t.min() == pytest.approx(0.0) and t.max() >= episode.data.time - 0.05
    assert len(rec.values("robot/mobile_base", "Transform3D:translation")) == len(t)
    plans = rec.paths("world/plans")
    assert any(p.endswith("_pregrasp") for p in plans) and any(p.endswith("_base") for p in plans)
    texts = rec.texts()
    assert any("suction on" in x for x in texts) and any("stem gave way" in x for x in texts)
    assert rec.static("world/tcp/trace", "LineStrips3D:strips")
    # the executed TCP path moves: the robot really drove and reached
    tcp = np.array([row[0] for row in rec.values("world/tcp", "Points3D:positions")])
    assert np.ptp(tcp[:, 0]) > 0.3


def _metrics(out_dir) -> dict:
    metrics = json.loads((out_dir / "metrics.json").read_text())
    return {k: v for k, v in metrics.items() if k not in TIMING_KEYS}


def test_same_seed_same_metrics(tmp_path):
    args = [*SMALL, "--fruits", "2", "--no-record"]
    assert main(["run", *args, "--out", str(tmp_path / "a")]) == 0
    assert main(["run", *args, "--out", str(tmp_path / "b")]) == 0
    a, b = _metrics(tmp_path / "a"), _metrics(tmp_path / "b")
    assert a == b
    for key in (
        "fruits_total",
        "fruits_reachable",
        "success_all",
        "cycle_time_s",
        "picks_per_hour",
        "planning_time_s",
        "path_length_joint_rad",
        "path_length_tcp_m",
        "robot_obstacle_contacts",
        "max_penetration_m",
        "ik_failures",
        "tracking_error_max_rad",
        "replans",
        "sim_time_s",
        "fruit",
    ):
        assert key in json.loads((tmp_path / "a" / "metrics.json").read_text())


def test_unreachable_fruit_is_recorded_and_the_episode_goes_on(tmp_path):
    from picksim.robots.robot import load_robot
    from picksim.sim.episode.pick_episode import PickEpisode
    from picksim.sim.world import build_world

    scene = generators.generate("orchard", 0, rows=1, trees_per_row=2)
    high = Fruit("sky_apple", (0.0, -1.2, 3.2), 0.04, (0.0, -1.2, 3.27), 10.0)
    scene = dataclasses.replace(scene, fruit=(high, *scene.fruit))
    episode = PickEpisode(build_world(scene, load_robot()), "de-astar", 0, None)
    outcomes = {o.name: o for o in episode.run()}
    sky = outcomes["sky_apple"]
    assert not sky.reachable and not sky.picked and "unreachable" in sky.reason
    assert len(outcomes) == len(scene.fruit)
    assert any(o.picked for o in outcomes.values())


def test_a_stance_whose_arm_path_the_planner_did_not_find_is_a_failure_not_unreachable(
    monkeypatch,
):
    """Where the wide search finds a stance and only the arm's path from home is missing (the
    planner's budget ran out), the fruit is reachable (the oracle says so too): it counts in
    the denominator as a failed pick, never as unreachable."""
    from picksim.planner.pick.stance import StanceFailure
    from picksim.planner.pick.stance_search import NO_HOME_PATH, StanceSearch
    from picksim.sim.evaluation.episode_job import run_pick

    real = StanceSearch.stance
    missing = f"wide search: base cannot get there: {NO_HOME_PATH} (budget_exhausted)"

    def stance(self, fruit, *args, **kwargs):
        if fruit.name == "apple_0_0_0":
            return StanceFailure(missing, 7, 0, stance_exists=True)
        return real(self, fruit, *args, **kwargs)

    monkeypatch.setattr(StanceSearch, "stance", stance)
    m = run_pick("orchard", 901, "de-astar", 2, order="nearest")
    out = {f["name"]: f for f in m["fruit"]}["apple_0_0_0"]
    assert out["reachable"] and out["attempted"] and not out["picked"]
    assert out["stage"] == "stance" and out["reason"].startswith(missing), out["reason"]
    assert m["fruits_reachable"] == 2 and m["fruits_picked"] == 1


def test_a_retried_fruit_reports_the_contacts_of_both_tries(monkeypatch):
    """A fruit whose first try failed before the cup touched it is tried again after the
    others; its row must still hold the first try's contacts (orchard 10704 at sway 0.04: 262
    steps in contact in the first try were in the episode's total and in no fruit's row)."""
    from picksim.robots.robot import load_robot
    from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
    from picksim.sim.world import build_world

    scene = generators.generate("orchard", 0, rows=1, trees_per_row=2)
    episode = PickEpisode(build_world(scene, load_robot()), "de-astar", 0, None, max_fruits=1,
                          order="nearest")  # fmt: skip
    tries = iter([
        FruitOutcome("f", reachable=True, attempted=True, stage="pregrasp", reason="stopped",
                     contacts=5, max_penetration_m=0.004, touched=["leaf_a"]),
        FruitOutcome("f", reachable=True, attempted=True, stage="approach", reason="missed",
                     contacts=2, max_penetration_m=0.001, touched=["leaf_b"]),
    ])  # fmt: skip
    monkeypatch.setattr(episode, "_try", lambda fruit: next(tries))
    (out,) = episode.run()
    assert out.tries == 2 and out.stage == "approach"
    assert out.contacts == 7 and out.max_penetration_m == 0.004
    assert out.touched == ["leaf_a", "leaf_b"]


def test_a_fruit_the_approach_ended_off_is_tried_again_after_the_others(monkeypatch):
    """An approach that ends with the cup off the fruit (a swaying fruit out of reach of a new
    line, a motion the tracking guard stopped) leaves it on its stem: it is tried once more
    after the others (orchard 10710 at sway 0.04 and 17404 at sway 0.03 each lost one fruit
    so), and its row says both tries."""
    from picksim.robots.robot import load_robot
    from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
    from picksim.sim.world import build_world

    scene = generators.generate("orchard", 0, rows=1, trees_per_row=2)
    episode = PickEpisode(build_world(scene, load_robot()), "de-astar", 0, None, max_fruits=1,
                          order="nearest")  # fmt: skip
    calls = []
    tries = iter([
        FruitOutcome("f", reachable=True, attempted=True, stage="approach",
                     reason="approach: cup missed the fruit by 2.8 cm"),
        FruitOutcome("f", reachable=True, attempted=True, stage="approach",
                     reason="approach: stopped, tracking: error 0.054 rad"),
    ])  # fmt: skip
    monkeypatch.setattr(episode, "_try", lambda fruit: calls.append(fruit.name) or next(tries))
    (out,) = episode.run()
    assert len(calls) == 2 and out.tries == 2 and "tracking" in out.reason


def test_contacts_of_the_recovery_after_a_failed_pick_are_the_fruits(monkeypatch):
    """The recovery after a failed pick (the arm back home) is part of that fruit's try: a
    contact there belongs in its row (orchard 10717 at sway 0.04: the wrist touched a swaying
    neighbour on the way home, 28 steps in the episode's total and in no fruit's row)."""
    from picksim.robots.robot import load_robot
    from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
    from picksim.sim.world import build_world

    scene = generators.generate("orchard", 0, rows=1, trees_per_row=2)
    episode = PickEpisode(build_world(scene, load_robot()), "de-astar", 0, None, max_fruits=1,
                          order="nearest")  # fmt: skip
    # a stage not tried again (a retried one would be returned twice)
    failed = FruitOutcome("f", reachable=True, attempted=True, stage="pull", reason="stem held",
                          contacts=1, touched=["leaf_a"])  # fmt: skip

    def recover(fruit):
        tally = episode.contacts.attempt
        tally.steps_in_contact += 3
        tally.max_penetration_m = 0.002
        tally.touched.add("fruit/neighbour")
        return ""

    monkeypatch.setattr(episode, "pick", lambda fruit: failed)
    monkeypatch.setattr(episode, "recover", recover)
    (out,) = episode.run()
    assert out.contacts == 4 and out.max_penetration_m == 0.002
    assert out.touched == ["fruit/neighbour", "leaf_a"]


def test_nearest_each_drives_to_a_stance_of_its_own_for_every_fruit():
    """The issue's baseline ("nearest-each", picksim before stance sharing) drives the base
    once per picked fruit, where "nearest" picks a fruit from where the base stands when the
    arm reaches it (this scene: 4 fruit on two trees, 3 drives). Same fruit, same order."""
    from picksim.sim.evaluation.episode_job import run_pick

    scene = generators.generate("orchard", 0, rows=1, trees_per_row=2)
    shared = run_pick(scene, 0, "de-astar", 4, order="nearest")
    each = run_pick(scene, 0, "de-astar", 4, order="nearest-each")
    assert shared["fruits_picked"] == each["fruits_picked"] == 4
    assert shared["base_drives"] < 4 and each["base_drives"] == 4
    assert [f["name"] for f in each["fruit"]] == [f["name"] for f in shared["fruit"]]
    assert each["robot_obstacle_contacts"] == 0
    for m in (shared, each):  # no plan to report
        assert m["visit_plan"] == {"stances": None, "drive_s": None, "nearest_drive_s": None}
