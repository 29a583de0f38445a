"""`picksim run --connect/--spawn` end to end against a real `rerun` server process: the server
receives the episode while it runs and episode.rrd is still complete; bad URLs and viewers that
cannot start are exit 2 with one line and no output; a stream that drops mid-run is a warning."""

import json
import os
import signal
import stat

import pytest

from picksim.sim.cli.main import build_parser, main
from picksim.sim.recording import recording
from picksim.sim.recording.recording import (
    DEFAULT_VIEWER_PORT,
    DEFAULT_VIEWER_URL,
    EpisodeRecorder,
    viewer_url,
)
from tests.sim.recording.rerun_server import (
    RerunServer,
    chunk_paths,
    free_port,
    read,
    rerun_binary,
    same_data,
    settle,
    stop_pid,
)

EPISODE = ["run", "--scene", "orchard", "--seed", "0", "--fruits", "1"]


@pytest.fixture
def server(tmp_path):
    srv = RerunServer(tmp_path / "received.rrd", tmp_path / "server.log")
    yield srv
    srv.stop()


def _complete(out) -> None:
    """episode.rrd holds the whole episode: poses to the end, joints, the trace, the events."""
    metrics = json.loads((out / "metrics.json").read_text())
    rec = read(out / "episode.rrd")
    times = rec.times("robot/wrist_3_link")
    assert times.max() == pytest.approx(metrics["sim_time_s"], abs=0.05)
    assert len(rec.times("plots/joints/elbow_joint")) == len(times)
    assert rec.static("world/tcp/trace", "LineStrips3D:strips")
    assert rec.static("robot/upper_arm_link/upper_arm_link_0", "Mesh3D:vertex_positions")
    assert metrics["fruits_picked"] == 1


def test_connect_streams_the_episode_to_a_real_server(server, tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*EPISODE, "--out", str(out), "--connect", server.url]) == 0
    assert "warning" not in capsys.readouterr().err
    server.stop()
    _complete(out)
    mine, got = read(out / "episode.rrd"), read(server.save)
    assert same_data(mine, got) == []
    assert len(mine.paths()) > 100
    # streamed while it ran: robot poses reached the server before the episode's last event
    order = chunk_paths(server.save)
    first_pose = order.index(("/robot/wrist_3_link", False))
    last_event = max(k for k, (p, _) in enumerate(order) if p == "/events")
    assert first_pose < last_event


def test_spawn_starts_rerun_spawned_process_and_streams_to_it(tmp_path, monkeypatch, capsys):
    """No display here, so Rerun's spawn runs a stand-in `viewer`: the same binary in server
    mode, saving what it receives (Rerun's spawn still starts it, waits and connects)."""
    pidfile, save = tmp_path / "viewer.pid", tmp_path / "received.rrd"
    fake = tmp_path / "rerun-viewer"
    fake.write_text(
        f'#!/bin/sh\necho $$ > "{pidfile}"\nexec "{rerun_binary()}" "$@" --save "{save}"\n'
    )
    fake.chmod(fake.stat().st_mode | stat.S_IXUSR)
    monkeypatch.setattr(recording, "_viewer_executable", lambda: str(fake))
    monkeypatch.setenv("RERUN_APP_ONLY", "true")
    port, out = free_port(), tmp_path / "run"
    try:
        assert main([*EPISODE, "--out", str(out), "--spawn", str(port)]) == 0
        assert pidfile.exists(), "Rerun's spawn did not start the viewer executable"
    finally:
        if pidfile.exists():
            settle(save)
            stop_pid(int(pidfile.read_text()))
    assert "warning" not in capsys.readouterr().err
    _complete(out)
    assert same_data(read(out / "episode.rrd"), read(save)) == []


@pytest.mark.skipif(
    bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")),
    reason="would open a real viewer window",
)
def test_spawn_without_a_display_is_exit_2_one_line(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*EPISODE, "--out", str(out), "--spawn", str(free_port())]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Rerun Viewer" in err, err
    assert not out.exists()


def test_spawn_with_no_viewer_executable_is_exit_2_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(recording, "_viewer_executable", lambda: str(tmp_path / "no-rerun"))
    out = tmp_path / "run"
    assert main([*EPISODE, "--out", str(out), "--spawn", str(free_port())]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "cannot spawn" in err, err
    assert not out.exists()


@pytest.mark.parametrize(
    "flags, needle",
    [
        (["--connect", "garbage"], "--connect"),
        (["--connect", "rerun+http://127.0.0.1:99999/proxy"], "port"),
        (["--spawn", "abc"], "--spawn"),
        (["--connect", "--spawn"], "not allowed"),
    ],
)
def test_malformed_live_flags_exit_2_one_line_no_output(tmp_path, capsys, flags, needle):
    out = tmp_path / "run"
    try:
        code = main([*EPISODE, "--out", str(out), *flags])
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2 and len(err.strip().splitlines()) == 1 and needle in err, err
    assert not out.exists()


def test_unreachable_connect_is_exit_2_one_line_no_output(tmp_path, capsys):
    url = viewer_url(free_port())
    out = tmp_path / "run"
    assert main([*EPISODE, "--out", str(out), "--connect", url]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "cannot reach" in err and url in err, err
    assert not out.exists()


def test_stream_dropping_mid_run_warns_and_keeps_the_file(server, tmp_path, monkeypatch, capsys):
    """The server dies (SIGKILL) right after the first live batch: the run goes on, ends with one
    warning line, and episode.rrd is complete."""
    send = EpisodeRecorder._send_pending

    def send_then_kill(self, final):
        send(self, final)
        if not final and server.proc.poll() is None:
            server.stop(signal.SIGKILL)

    monkeypatch.setattr(EpisodeRecorder, "_send_pending", send_then_kill)
    out = tmp_path / "run"
    assert main([*EPISODE, "--out", str(out), "--connect", server.url]) == 0
    assert server.proc.poll() is not None, "the episode sent nothing live"
    err = capsys.readouterr().err
    warnings = [line for line in err.splitlines() if "warning" in line]
    assert len(warnings) == 1 and server.url in warnings[0] and "dropped" in warnings[0], err
    assert "Traceback" not in err
    _complete(out)


def test_flags_default_to_rerun_defaults():
    parser = build_parser()
    args = parser.parse_args(["run", "--connect"])
    assert args.connect == DEFAULT_VIEWER_URL and args.spawn is None
    assert parser.parse_args(["run", "--spawn"]).spawn == DEFAULT_VIEWER_PORT
    headless = parser.parse_args(["run"])
    assert headless.connect is None and headless.spawn is None
