"""`picksim planners` lists built-in and plugin planners; a plugin runs in `picksim eval` (in
its worker processes), and a broken one is one line and exit 2 for run, eval and mbm-bench."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from picksim.planner import plugins
from picksim.planner.registry import PLANNERS
from picksim.sim.cli.main import main
from tests.paths import MBM
from tests.planner.plugin_dist import write_example_dist

MODULES = ("pt_example_planner", "pt_clash", "pt_raises_on_import", "pt_bad_factories")
PICKSIM = Path(sys.executable).with_name("picksim")


@pytest.fixture
def site(tmp_path, monkeypatch):
    """pt-plugins 0.1 on sys.path (tests/planner/plugin_dist.py), registry caches cleared."""
    path = write_example_dist(tmp_path / "site")
    monkeypatch.syspath_prepend(str(path))
    plugins.clear_cache()
    yield path
    plugins.clear_cache()
    for m in MODULES:
        sys.modules.pop(m, None)


def test_planners_lists_every_planner_with_origin_and_description(site, capsys):
    assert main(["planners"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split() == ["name", "origin", "description"]
    rows = {tuple(line.split()[:2]): line for line in lines[1:] if "built-in" in line}
    assert {name for name, _ in rows} == set(PLANNERS)
    assert "Classic lattice A*" in rows[("astar", "built-in")]
    mine = {line.split()[0]: line for line in lines[1:] if "pt-plugins 0.1" in line}
    assert "Straight line if valid, else a seeded bidirectional RRT" in mine["pt-example"]
    assert "SHADOWED: name taken by the built-in" in mine["astar"]
    assert "BROKEN: cannot import pt_not_there:make: ModuleNotFoundError" in mine["pt-missing"]
    assert "BROKEN: pt_bad_factories:raises() failed: RuntimeError" in mine["pt-raises"]
    assert len(lines) == 1 + len(PLANNERS) + 6


@pytest.mark.parametrize("name", ["pt-missing", "pt-raises", "no-such-planner"])
def test_a_broken_or_unknown_plugin_is_one_line_and_exit_2(site, tmp_path, capsys, name):
    runs = [
        ["run", "--scene", "orchard", "--fruits", "1", "--no-record", "--out", str(tmp_path / "r")],
        ["eval", "--scene", "orchard", "--seeds", "0:1", "--out", str(tmp_path / "e")],
    ]
    if MBM.is_dir():
        runs.append(["mbm-bench", "--problems", str(MBM / "box.json"), "--urdf",
                     str(MBM / "ur5_spherized.urdf"), "--srdf", str(MBM / "ur5.srdf"),
                     "--out", str(tmp_path / "m.csv")])  # fmt: skip
    for argv in runs:
        assert main([*argv, "--planner", name]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and f"planner {name!r}" in err and "Traceback" not in err
        assert ("is broken" in err) == (name != "no-such-planner")
    assert not [p for p in tmp_path.iterdir() if p.name != "site"]  # nothing written


def test_a_plugin_runs_in_eval_worker_processes(site, tmp_path):
    """A subprocess with the plugin on PYTHONPATH: the pool's spawned workers must find it."""
    out = tmp_path / "eval"
    argv = [str(PICKSIM), "eval", "--scene", "orchard", "--seeds", "0:1", "--fruits", "1",
            "--planner", "pt-example", "--workers", "1", "--record", "none", "--no-progress",
            "--out", str(out)]  # fmt: skip
    env = {**os.environ, "PYTHONPATH": str(site)}
    proc = subprocess.run(argv, env=env, cwd=tmp_path, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr
    with (out / "results.csv").open() as f:
        (row,) = csv.DictReader(f)
    assert row["planner"] == "pt-example" and row["status"] == "ok", row["error"]
    assert row["fruits_attempted"] == "1" and row["fruits_total"] == "1"
    (episode,) = [json.loads(f.read_text()) for f in (out / "episodes").glob("*.json")]
    assert episode["status"] == "ok" and episode["spec"]["planner"] == "pt-example"


@pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")
def test_a_plugin_runs_in_mbm_bench(site, tmp_path, capsys):
    out = tmp_path / "mbm.csv"
    argv = ["mbm-bench", "--problems", str(MBM / "box.json"), "--urdf",
            str(MBM / "ur5_spherized.urdf"), "--srdf", str(MBM / "ur5.srdf"), "--ignore-pair",
            "fts_robotside:wrist_2_link", "--limit", "2", "--planner", "pt-example",
            "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["planner"], r["solved"], r["recheck_ok"]) for r in rows] == [
        ("pt-example", "1", "1")
    ] * 2
    assert "| box | pt-example | 2/2 |" in capsys.readouterr().out
