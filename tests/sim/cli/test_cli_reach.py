"""`picksim reach` writes its JSON (atomically) and prints a table; bad input is exit 2 with one
line and no file; `picksim eval --oracle` puts the oracle's verdict in each episode's metrics
and its coverage in report.md."""

import json
import subprocess
import sys

import pytest

from picksim.sim.cli.main import main
from picksim.sim.evaluation.episode_job import with_oracle
from picksim.sim.evaluation.eval_report import render_report


def test_reach_writes_json_and_table(tmp_path, capsys):
    out = tmp_path / "reach.json"
    argv = ["reach", "--scene", "trellis", "--seed", "100", "--fruits", "2", "--out", str(out)]
    assert main(argv) == 0
    report = json.loads(out.read_text())
    assert report["scene"] == "trellis-100" and report["seed"] == 100
    assert [f["name"] for f in report["fruit"]] == ["tomato_0_0", "tomato_0_1"]
    assert all(isinstance(f["reachable"], bool) and f["why"] for f in report["fruit"])
    assert report["fruits_reachable"] == sum(f["reachable"] for f in report["fruit"])
    assert report["fruits_total"] == 2 and report["versions"]["mujoco"].startswith("4.0")
    assert report["wall_time_s"] > 0 and report["ik_solves"] > 0
    printed = capsys.readouterr().out
    assert "tomato_0_1" in printed and "reachable by some stance" in printed
    assert [p.name for p in tmp_path.iterdir()] == ["reach.json"]  # no temporary left


def _bad_cases(tmp_path):
    bad_scene = tmp_path / "bad.json"
    bad_scene.write_text("{ not json")
    out = str(tmp_path / "reach.json")
    return [
        (["--scene", str(bad_scene), "--out", out], "JSON"),
        (["--scene", "volcano", "--out", out], "unknown scene"),
        (["--scene", "shelf", "--fruits", "0", "--out", out], "--fruits"),
        (["--scene", "shelf", "--seed", "-1", "--out", out], "--seed"),
        (["--scene", "shelf", "--max-ik-solves", "0", "--out", out], "--max-ik-solves"),
        (["--scene", "shelf", "--out", str(tmp_path / "missing" / "r.json")], "does not exist"),
    ]


def test_bad_input_is_one_line_exit_2_no_file(tmp_path, capsys):
    for args, text in _bad_cases(tmp_path):
        assert main(["reach", *args]) == 2, args
        err = capsys.readouterr().err
        assert len(err.strip().splitlines()) == 1 and text in err, (args, err)
        assert not (tmp_path / "reach.json").exists()
        assert not (tmp_path / "missing").exists()


def test_bad_scene_file_from_the_shell(tmp_path):
    args, _ = _bad_cases(tmp_path)[0]
    proc = subprocess.run(
        [sys.executable, "-m", "picksim.sim.cli.main", "reach", *args],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "Traceback" not in proc.stderr
    assert not (tmp_path / "reach.json").exists()


def test_with_oracle_counts():
    metrics = {
        "fruit": [
            {"name": "a", "picked": True, "reachable": True, "attempted": True},
            {"name": "b", "picked": False, "reachable": False, "attempted": False},
            {"name": "c", "picked": False, "reachable": True, "attempted": True},
        ]
    }
    reach = {
        "fruit": [
            {"name": "a", "reachable": True, "why": {}},
            {"name": "b", "reachable": True, "why": {}},
            {"name": "c", "reachable": False, "why": {"reason": "pre-grasp in collision"}},
        ],
        "ik_solves": 10,
        "wall_time_s": 1.0,
    }
    out = with_oracle(metrics, reach)
    assert [f["oracle_reachable"] for f in out["fruit"]] == [True, True, False]
    assert out["fruit"][2]["oracle_reason"] == "pre-grasp in collision"
    o = out["oracle"]
    assert (o["fruits"], o["fruits_reachable"], o["picked"]) == (3, 2, 1)
    assert (o["stance_found"], o["stance_found_unreachable"]) == (1, 1)


@pytest.fixture(scope="module")
def oracle_eval(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval") / "oracle"
    argv = ["eval", "--scene", "trellis", "--seeds", "100:101", "--fruits", "2", "--oracle"]
    assert main([*argv, "--workers", "1", "--no-progress", "--out", str(out)]) == 0
    return out, argv


def test_eval_oracle_metrics_and_report(oracle_eval):
    out, _ = oracle_eval
    (episode,) = [json.loads(f.read_text()) for f in (out / "episodes").glob("*.json")]
    assert episode["status"] == "ok" and episode["spec"]["oracle"] is True
    metrics = episode["metrics"]
    assert all(isinstance(f["oracle_reachable"], bool) for f in metrics["fruit"])
    assert metrics["oracle"]["fruits"] == 2
    assert metrics["oracle"]["stance_found_unreachable"] == 0
    report = (out / "report.md").read_text()
    assert "## Reachability oracle" in report and "stance coverage" in report
    assert json.loads((out / "eval.json").read_text())["settings"]["oracle"] is True


def test_eval_resume_without_oracle_is_refused(oracle_eval, capsys):
    out, argv = oracle_eval
    plain = [a for a in argv if a != "--oracle"]
    assert main([*plain, "--workers", "1", "--no-progress", "--resume", "--out", str(out)]) == 2
    assert "oracle" in capsys.readouterr().err


def test_report_without_oracle_has_no_oracle_section():
    settings = {"scenes": ["x"], "seeds": "0:1", "planners": ["p"], "sways": [0.0], "fruits": 1}
    assert "Reachability oracle" not in render_report([], {"settings": settings}, [])
