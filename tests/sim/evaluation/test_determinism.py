"""Same inputs, same metrics: budgets count work, never seconds, so neither machine load nor the
number of workers may change an episode (timings aside)."""

import json
import os
import subprocess
import sys

from picksim.sim.cli.main import main
from picksim.sim.evaluation.episode_metrics import TIMING_KEYS


def _metrics(path) -> dict:
    metrics = json.loads(path.read_text())
    return {k: v for k, v in metrics.items() if k not in TIMING_KEYS}


def test_an_episode_is_the_same_idle_and_with_every_core_busy(tmp_path):
    args = ["run", "--scene", "trellis", "--seed", "1001", "--fruits", "3", "--no-record"]
    assert main([*args, "--out", str(tmp_path / "idle")]) == 0
    hogs = [
        subprocess.Popen([sys.executable, "-c", "while True: pass"])
        for _ in range(os.cpu_count() or 1)
    ]
    try:
        assert main([*args, "--out", str(tmp_path / "busy")]) == 0
    finally:
        for h in hogs:
            h.kill()
            h.wait()
    idle, busy = _metrics(tmp_path / "idle/metrics.json"), _metrics(tmp_path / "busy/metrics.json")
    assert idle["fruits_attempted"] >= 1  # the episode did real work, not only give up
    assert idle == busy


def _episodes(out) -> dict:
    rows = {}
    for f in sorted((out / "episodes").glob("*.json")):
        row = json.loads(f.read_text())
        assert row["status"] == "ok", row
        rows[row["key"]] = {k: v for k, v in row["metrics"].items() if k not in TIMING_KEYS}
    return rows


def test_eval_gives_the_same_metrics_with_one_or_two_workers(tmp_path):
    common = ["eval", "--scene", "orchard", "--scene", "trellis", "--scene", "shelf"]
    common += ["--seeds", "2000:2002", "--fruits", "1", "--no-progress"]
    assert main([*common, "--workers", "1", "--out", str(tmp_path / "one")]) == 0
    assert main([*common, "--workers", "2", "--out", str(tmp_path / "two")]) == 0
    one, two = _episodes(tmp_path / "one"), _episodes(tmp_path / "two")
    assert len(one) == 6
    assert one == two
