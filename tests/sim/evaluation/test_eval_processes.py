"""`picksim eval` process hygiene: kill -9 of the parent leaves no worker (nor the pool's
resource tracker) behind, Ctrl-C stops with exit 130, one line and the finished episodes kept,
both resume to completion; a Ray address where nothing answers is exit 2 and writes nothing."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from picksim.sim.cli.main import main
from tests.paths import ROOT

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")

JOB = ["eval", "--scene", "orchard", "--fruits", "1", "--workers", "2", "--no-progress"]
WAIT_S = 240  # generous: the first episodes include numba compilation on a loaded machine
GONE_S = 5.0


def _stat(pid: int) -> tuple[str, int] | None:
    """(state, ppid) of a process, None once it is gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    fields = text[text.rindex(")") + 2 :].split()
    return fields[0], int(fields[1])


def _alive(pid: int) -> bool:
    st = _stat(pid)
    return st is not None and st[0] not in ("Z", "X")


def _descendants(root: int) -> set[int]:
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (st := _stat(int(entry.name))):
            parents[int(entry.name)] = st[1]
    found, frontier = set(), {root}
    while frontier:
        frontier = {pid for pid, ppid in parents.items() if ppid in frontier} - found
        found |= frontier
    return found


def _workers(root: int) -> set[int]:
    out = set()
    for pid in _descendants(root):
        try:
            if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes():
                out.add(pid)
        except FileNotFoundError:
            pass
    return out


def _as_shell_job() -> None:
    """What a shell does for its jobs: SIGINT at its default, not blocked. The pytest process
    may have it ignored or blocked by then (a library an earlier test loaded: a fresh-clone
    suite run saw the eval ignore the SIGINT, run on 15 s and exit 0), and a child inherits
    both; Python then never raises KeyboardInterrupt."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def _start(out: Path, seeds: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "picksim.sim.cli.main", *JOB, "--seeds", seeds, "--out", str(out)],
        cwd=ROOT,
        preexec_fn=_as_shell_job,
        start_new_session=True,  # its own process group, as a shell job: killpg = Ctrl-C
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )


def _wait_for(cond, proc: subprocess.Popen, what: str) -> None:
    deadline = time.monotonic() + WAIT_S
    while not cond():
        assert proc.poll() is None, f"eval ended before {what}: {proc.stderr.read().decode()}"
        assert time.monotonic() < deadline, f"no {what} after {WAIT_S} s"
        time.sleep(0.05)


def _seconds_until_gone(pids: set[int]) -> float:
    t0 = time.monotonic()
    while any(_alive(p) for p in pids) and time.monotonic() - t0 < GONE_S:
        time.sleep(0.05)
    left = {p for p in pids if _alive(p)}
    assert not left, f"still alive {GONE_S} s after: {left}"
    return time.monotonic() - t0


def _stored(out: Path) -> dict[str, bytes]:
    return {f.name: f.read_bytes() for f in (out / "episodes").glob("*.json")}


def _resume_completes(out: Path, seeds: str, n: int, before: dict[str, bytes]) -> None:
    assert main([*JOB, "--seeds", seeds, "--out", str(out), "--resume"]) == 0
    after = _stored(out)
    assert len(after) == n
    assert all(json.loads(data)["status"] == "ok" for data in after.values())
    for name, data in before.items():  # finished episodes are kept and not run again
        assert after[name] == data


def test_kill9_leaves_no_process_and_resume_completes(tmp_path):
    out = tmp_path / "killed"
    proc = _start(out, "0:2")
    try:
        _wait_for(lambda: len(_workers(proc.pid)) == 2, proc, "two workers")
        ours = _descendants(proc.pid)  # the workers and multiprocessing's resource tracker
    finally:
        proc.kill()
        proc.wait()
        proc.stderr.close()
    took = _seconds_until_gone(ours)
    print(f"{len(ours)} children gone {took:.2f} s after kill -9")
    _resume_completes(out, "0:2", 2, _stored(out))


def test_ctrl_c_exits_130_one_line_keeps_episodes_and_resume_completes(tmp_path):
    out = tmp_path / "interrupted"
    proc = _start(out, "0:6")  # 4+ episodes still to run at the first stored one
    try:
        _wait_for(lambda: _stored(out), proc, "stored episode")
        ours = _descendants(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole group
        t0 = time.monotonic()
        code = proc.wait(timeout=60)
        print(f"exit {code} {time.monotonic() - t0:.2f} s after SIGINT")
        err = proc.stderr.read().decode()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
        proc.stderr.close()
    assert code == 130, err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    assert "continue with --resume" in err
    _seconds_until_gone(ours)
    before = _stored(out)
    assert 1 <= len(before) < 6
    _resume_completes(out, "0:6", 6, before)


def test_ray_address_without_cluster_exit_2_one_line_nothing_written(tmp_path, capfd):
    pytest.importorskip("ray")
    out = tmp_path / "ray"
    argv = [*JOB, "--seeds", "0:2", "--backend", "ray", "--address", "127.0.0.1:1"]
    t0 = time.monotonic()
    code = main([*argv, "--out", str(out)])
    took = time.monotonic() - t0
    err = capfd.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1 and "127.0.0.1:1" in err, err
    assert "no Ray cluster answers" in err
    assert not out.exists()
    assert took < 10
