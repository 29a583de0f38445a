"""`picksim robots` and `--robot`: the built-in arms are listed; a bad robot is one line, exit 2,
and no output."""

import json

import numpy as np
import pytest
from matplotlib import image as mpimg

from picksim.sim.cli.main import main
from tests.sim.render.render_helpers import require_gl


def test_robots_lists_the_builtin_arms_with_their_reach(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out.splitlines()
    reach = {line.split()[0]: float(line.split()[2]) for line in out[:3]}
    assert list(reach) == ["ur3", "ur5", "ur10"]
    assert 0.4 < reach["ur3"] < reach["ur5"] < reach["ur10"] < 1.4
    assert "robot file" in out[-1]


@pytest.mark.parametrize("command", (["run", "--fruits", "1"], ["hold", "--duration", "0.1"]))
def test_an_unknown_robot_is_one_line_and_exit_2(tmp_path, capsys, command):
    out = tmp_path / "out"
    assert main([*command, "--robot", "ur7", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown robot 'ur7'" in err[0]
    assert not out.exists()


def test_a_bad_robot_file_is_one_line_and_exit_2(tmp_path, capsys):
    bad = tmp_path / "arm.json"
    bad.write_text(json.dumps({"urdf": "missing.urdf", "home_q": [0] * 6, "reach_q": [0] * 6}))
    out = tmp_path / "eval"
    argv = ["eval", "--scene", "orchard", "--seeds", "0:1", "--robot", str(bad), "--out", str(out)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "urdf 'missing.urdf' not found" in err[0]
    assert not out.exists()


def test_render_puts_the_chosen_robot_in_the_picture(tmp_path):
    require_gl()
    pictures = {}
    for name in ("ur3", "ur5"):
        out = tmp_path / f"{name}.png"
        argv = ["render", "--scene", "shelf", "--seed", "2", "--robot", name, "--view", "top"]
        assert main([*argv, "--width", "160", "--height", "120", "--out", str(out)]) == 0
        pictures[name] = mpimg.imread(out)
    assert pictures["ur3"].mean() > 0.4  # lit, not the near-black unlit render
    assert np.abs(pictures["ur3"] - pictures["ur5"]).max() > 0.2  # the arm differs


def test_the_report_names_the_robot():
    from picksim.sim.evaluation.eval_report import render_report

    settings = {"settings": {"scenes": ["orchard"], "seeds": "0:1", "planners": ["de-astar"],
                             "sways": [0.0], "fruits": None}}  # fmt: skip
    assert "robot ur5;" in render_report([], settings, [])
    settings["settings"]["robot"] = "ur10"
    assert "robot ur10;" in render_report([], settings, [])


def test_robots_show_checks_a_robot_file(tmp_path, capsys):
    from tests.robots.robot_files import ur10_file

    assert main(["robots", "--show", str(ur10_file(tmp_path))]) == 0
    out = capsys.readouterr().out
    assert out.startswith("my-ur10 ") and "reach 1.24 m" in out
    assert "spheres 9 links, 49 spheres" in out
