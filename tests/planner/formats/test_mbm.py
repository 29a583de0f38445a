"""MotionBenchMaker scenario reading: conventions (half extents, full cylinder length), errors."""

import json
from pathlib import Path

import numpy as np
import pytest

from picksim.planner.formats.mbm import load_scenario, load_validity
from tests.paths import MBM

JOINTS = ["a", "b"]


def write(tmp_path: Path, problems: list[dict]) -> Path:
    path = tmp_path / "tiny.json"
    path.write_text(json.dumps({"scenario": "tiny", "joints": JOINTS, "problems": problems}))
    return path


def test_obstacles_follow_the_scenes_convention(tmp_path):
    obstacles = [
        {"name": "shelf", "type": "box", "position": [1, 2, 3], "quat_wxyz": [0, 0, 0, 1],
         "half_extents": [0.1, 0.2, 0.3]},
        {"name": "can", "type": "cylinder", "position": [0, 0, 1], "quat_wxyz": [1, 0, 0, 0],
         "radius": 0.03, "length": 0.12},
        {"name": "ball", "type": "sphere", "position": [0, 1, 0], "radius": 0.05},
    ]  # fmt: skip
    path = write(tmp_path, [{"index": 7, "start": [0, 1], "goal": [1, 0], "obstacles": obstacles}])
    scenario = load_scenario(path)
    (problem,) = scenario.problems
    assert scenario.name == "tiny" and scenario.joints == ("a", "b") and problem.index == 7
    np.testing.assert_array_equal(problem.goal, [1.0, 0.0])
    shelf, can, ball = problem.obstacles
    assert shelf.shape == "box" and shelf.size == (0.1, 0.2, 0.3) and shelf.quat == (0, 0, 0, 1)
    assert can.shape == "cylinder" and can.size == (0.03, 0.06)  # half of the full length
    assert ball.size == (0.05,) and ball.quat == (1.0, 0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    "problem, message",
    [
        ({"index": 1, "start": [0], "goal": [0, 0], "obstacles": []}, "2 values"),
        ({"index": 1, "start": [0, 0], "goal": [0, 0],
          "obstacles": [{"name": "x", "type": "cone", "position": [0, 0, 0]}]}, "cone"),
        ({"index": 1, "start": [0, 0], "obstacles": []}, "KeyError"),
    ],
)  # fmt: skip
def test_malformed_scenarios_are_value_errors(tmp_path, problem, message):
    with pytest.raises(ValueError, match=message):
        load_scenario(write(tmp_path, [problem]))
    with pytest.raises(ValueError, match="cannot read"):
        load_scenario(tmp_path / "missing.json")


@pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")
def test_public_scenarios_load():
    validity = load_validity(MBM / "validity.json")
    for name in ("table_pick", "bookshelf_small", "box"):
        scenario = load_scenario(MBM / f"{name}.json")
        assert len(scenario.problems) == 100 and len(scenario.joints) == 6
        assert {p.index for p in scenario.problems} >= set(validity[name])
        shapes = {o.shape for p in scenario.problems for o in p.obstacles}
        assert shapes <= {"box", "cylinder", "sphere"}
    assert len(validity["bookshelf_small"]) == 96
