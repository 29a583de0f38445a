"""Every built-in robot picks fruit without touching anything, and a robot file with the UR10's
inputs runs the UR10's episode exactly (MuJoCo is the judge of contacts)."""

import json

import pytest

from picksim.sim.cli.main import main
from picksim.sim.evaluation.episode_metrics import TIMING_KEYS
from tests.robots.robot_files import ur10_file

ARGS = ["run", "--scene", "orchard", "--seed", "1", "--fruits", "2", "--no-record"]


def _metrics(path) -> dict:
    metrics = json.loads(path.read_text())
    return {k: v for k, v in metrics.items() if k not in TIMING_KEYS}


@pytest.fixture(scope="module")
def ur10_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("ur10")
    assert main([*ARGS, "--robot", "ur10", "--out", str(out)]) == 0
    return _metrics(out / "metrics.json")


@pytest.mark.parametrize("name", ("ur3", "ur10"))
def test_other_ur_arms_pick_with_no_contacts(tmp_path, name, ur10_run):
    if name == "ur10":
        metrics = ur10_run
    else:
        assert main([*ARGS, "--robot", name, "--out", str(tmp_path)]) == 0
        metrics = _metrics(tmp_path / "metrics.json")
    assert metrics["robot"] == name
    assert metrics["fruits_picked"] == 2, [f["reason"] for f in metrics["fruit"]]
    assert metrics["robot_obstacle_contacts"] == 0 and metrics["max_penetration_m"] == 0.0


def test_a_robot_file_of_the_ur10_gives_the_ur10_metrics(tmp_path, ur10_run):
    robot_file = ur10_file(tmp_path)  # the UR10 URDF, SRDF, poses, limits and sphere counts
    assert main([*ARGS, "--robot", str(robot_file), "--out", str(tmp_path / "file")]) == 0
    mine = _metrics(tmp_path / "file" / "metrics.json")
    assert mine.pop("robot") == "my-ur10"
    assert mine == {k: v for k, v in ur10_run.items() if k != "robot"}


def test_the_retreat_waits_for_the_jolt_of_the_stem_s_release_to_die_down():
    """Orchard seed 12401 with the UR3: apple_0_1_1's elbow swung 0.063 rad off its command
    after the stem gave way; the retreat, begun 0.15 s after the release, stopped at once out
    of its tracking tube and the fruit was lost. The arm now holds until it has settled
    (`pick_episode.DETACH_SETTLE_S`)."""
    import picksim

    metrics = picksim.run_episode("orchard", seed=12401, robot="ur3", fruits=8).metrics
    fruit = {f["name"]: f for f in metrics["fruit"]}
    assert fruit["apple_0_1_1"]["picked"], fruit["apple_0_1_1"]["reason"]
    assert metrics["fruits_picked"] == 8, [f["reason"] for f in metrics["fruit"]]
    assert metrics["robot_obstacle_contacts"] == 0
