"""The public API: a scene, an episode with a chosen planner and options, metrics, recording."""

import pytest

import picksim
from picksim.sim.errors import InputError


def test_an_episode_from_the_api_gives_metrics_and_a_readable_recording(tmp_path):
    scene = picksim.generate_scene("orchard", seed=0)
    out = tmp_path / "ep.rrd"
    result = picksim.run_episode(scene, seed=0, fruits=1, recording=out,
                                 planner_options={"tighten_rounds": 1})  # fmt: skip
    m = result.metrics
    assert m["scene"] and m["seed"] == 0 and m["planner"] == picksim.DEFAULT_PLANNER
    assert len(m["fruit"]) == 1 and m["fruits_picked"] in (0, 1)
    assert result.recording == out and out.stat().st_size > 0
    entities = picksim.read_recording(out).entities
    assert any(path.startswith("world") or "robot" in path for path in entities)


def test_bad_input_raises_with_one_line():
    with pytest.raises(InputError, match="unknown planner"):
        picksim.run_episode("orchard", planner="rrt*")
    with pytest.raises(ValueError, match="nope"):
        picksim.run_episode("orchard", fruits=1, planner_options={"nope": 1})
    assert "de-astar" in picksim.planners() and "orchard" in picksim.GENERATORS
