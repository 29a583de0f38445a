"""`picksim eval`: parallel rows equal serial episodes, SIGKILL + --resume loses and repeats
nothing, the Ray backend gives the same rows, bad arguments are exit 2 with one line."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from picksim.sim.cli.main import main
from picksim.sim.evaluation.episode_job import EpisodeSpec, run_episode
from picksim.sim.evaluation.episode_metrics import TIMING_KEYS
from tests.paths import ROOT

SMALL = ["--scene", "orchard", "--fruits", "1"]
PLANNERS = ["--planner", "de-astar", "--planner", "improved-astar"]


def _episodes(out: Path) -> dict[str, dict]:
    return {
        json.loads(f.read_text())["key"]: json.loads(f.read_text())
        for f in sorted((out / "episodes").glob("*.json"))
    }


def _stable(result: dict) -> dict:
    """A result without what varies between identical runs (timings, host, recording path)."""
    metrics = {k: v for k, v in result["metrics"].items() if k not in TIMING_KEYS}
    return {"spec": {**result["spec"], "recordings_dir": None}, "metrics": metrics}


@pytest.fixture(scope="module")
def two_workers(tmp_path_factory):
    out = tmp_path_factory.mktemp("eval") / "two"
    argv = ["eval", *SMALL, "--seeds", "1:3", *PLANNERS, "--workers", "2", "--no-progress"]
    assert main([*argv, "--out", str(out)]) == 0
    return out


def test_two_workers_equal_serial_episodes(two_workers):
    results = _episodes(two_workers)
    assert len(results) == 4
    for key, result in results.items():
        spec = EpisodeSpec(**result["spec"])
        assert spec.key == key
        assert result["status"] == "ok", result
        assert _stable(run_episode(spec)) == _stable(result)


def test_outputs_tables_report_plots(two_workers):
    import csv

    rows = list(csv.DictReader((two_workers / "results.csv").open()))
    assert len(rows) == 4
    assert {(r["planner"], r["seed"]) for r in rows} == {
        (p, s) for p in ("de-astar", "improved-astar") for s in ("1", "2")
    }
    results = _episodes(two_workers)
    for r in rows:
        key = EpisodeSpec(r["scene"], int(r["seed"]), r["planner"], 1, float(r["sway"])).key
        m = results[key]["metrics"]
        assert int(r["fruits_picked"]) == m["fruits_picked"]
        assert m["planning_time_s"]
        for stage, seconds in m["planning_time_s"].items():
            assert float(r[f"planning_time_s.{stage}"]) == pytest.approx(seconds)
        assert r["versions.mujoco"] == m["versions"]["mujoco"] and r["git_revision"]
    table = pq.read_table(two_workers / "results.parquet")
    assert table.num_rows == 4 and "success_reachable" in table.column_names
    assert table.schema.field("fruits_picked").type == "int64"
    report = (two_workers / "report.md").read_text()
    assert "## Paired comparison" in report and "de-astar - improved-astar" in report
    assert "95% CI" in report and "picks/h" in report
    for png in ("success.png", "planning_time.png", "path_length.png"):
        assert (two_workers / png).read_bytes()[:4] == b"\x89PNG"
        assert f"]({png})" in report
    assert not list(two_workers.rglob("*.part"))


def test_sigkill_then_resume_runs_each_episode_once(tmp_path):
    out = tmp_path / "killed"
    argv = ["eval", *SMALL, "--seeds", "3:6", "--workers", "1", "--no-progress", "--out", str(out)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "picksim.sim.cli.main", *argv],
        cwd=ROOT,
        start_new_session=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        deadline = time.monotonic() + 120
        while not list((out / "episodes").glob("*.json")) and time.monotonic() < deadline:
            assert proc.poll() is None, "eval ended before it was killed"
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    first = _episodes(out)
    assert 1 <= len(first) < 3
    before = {f.name: f.read_bytes() for f in (out / "episodes").glob("*.json")}
    assert main([*argv[:-2], "--out", str(out)]) == 2  # no silent overwrite without --resume
    assert main([*argv, "--resume"]) == 0
    after = _episodes(out)
    assert sorted(after) == sorted(f"orchard__seed{s}__de-astar__sway0" for s in (3, 4, 5))
    for name, data in before.items():  # finished episodes are not run again
        assert (out / "episodes" / name).read_bytes() == data
    lines = (out / "results.csv").read_text().splitlines()
    assert len(lines) == 4
    assert pq.read_table(out / "results.parquet").num_rows == 3
    assert main([*argv, "--resume"]) == 0  # nothing left to do: still complete, still 3 rows
    assert len(_episodes(out)) == 3


def test_resume_with_other_settings_is_refused(two_workers, capsys):
    argv = ["eval", "--scene", "orchard", "--fruits", "2", "--seeds", "1:3", *PLANNERS]
    assert main([*argv, "--resume", "--no-progress", "--out", str(two_workers)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "fruits was 1, now 2" in err


def test_ray_backend_gives_the_same_rows(two_workers, tmp_path):
    import ray

    out = tmp_path / "ray"
    argv = ["eval", *SMALL, "--seeds", "1:3", "--planner", "de-astar", "--backend", "ray"]
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        assert main([*argv, "--workers", "2", "--no-progress", "--out", str(out)]) == 0
    finally:
        ray.shutdown()
    local = _episodes(two_workers)
    remote = _episodes(out)
    assert len(remote) == 2
    for key, result in remote.items():
        assert _stable(result) == _stable(local[key])


@pytest.mark.parametrize(
    "extra, needle",
    [
        (["--seeds", "5:5"], "--seeds"),
        (["--seeds", "a:b"], "--seeds"),
        (["--seeds", "3"], "--seeds"),
        (["--seeds", "-1:2"], "--seeds"),
        (["--seeds", "0:2", "--planner", "magic"], "unknown planner"),
        (["--seeds", "0:2", "--scene", "volcano"], "unknown scene"),
        (["--seeds", "0:2", "--workers", "0"], "--workers"),
        (["--seeds", "0:2", "--backend", "slurm"], "invalid choice"),
        (["--seeds", "0:2", "--address", "auto"], "--address needs --backend ray"),
        (["--seeds", "0:2", "--sway", "0.5"], "--sway"),
    ],
)
def test_bad_arguments_exit_2_one_line(tmp_path, capsys, extra, needle):
    out = tmp_path / "out"
    try:
        code = main(["eval", "--scene", "orchard", *extra, "--out", str(out)])
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and needle in err, err
    assert not out.exists()


def test_unwritable_output_folder_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")  # root can write anywhere, but not below a file
    code = main(["eval", *SMALL, "--seeds", "0:1", "--out", str(blocker / "out")])
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "cannot write" in err, err
