"""A real Rerun gRPC server for tests: the `rerun` binary bundled with the SDK, on a free local
port, saving everything it receives to an `.rrd` (`rerun --port P --save FILE`: no viewer, no
display). Also the helpers the live-streaming tests share."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import time
import warnings
from pathlib import Path

import pytest
import rerun.chunk as rrc

from picksim.sim.recording.recording import _viewer_executable, viewer_url
from picksim.sim.recording.recording_reader import Recording

START_TIMEOUT_S = 20.0


def rerun_binary() -> str:
    """The bundled `rerun` executable (skip the test where the wheel has none)."""
    exe = _viewer_executable()
    if exe is None:
        pytest.skip("rerun-sdk ships no `rerun` binary here")
    return exe


def free_port() -> int:
    """A TCP port nothing listens on right now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def listening(port: int) -> bool:
    try:
        socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
        return True
    except OSError:
        return False


def wait_listening(port: int, alive=lambda: True, timeout_s: float = START_TIMEOUT_S) -> None:
    """Block until something listens on `port` (fail if `alive()` turns false or time runs out)."""
    deadline = time.monotonic() + timeout_s
    while not listening(port):
        assert alive(), f"the rerun server for port {port} exited"
        assert time.monotonic() < deadline, f"nothing listens on port {port}"
        time.sleep(0.05)


def settle(path: Path, quiet_s: float = 0.5, timeout_s: float = 15.0) -> None:
    """Wait until the server's --save file has stopped growing for `quiet_s`: the SDK's flush
    returns once the data is sent, not once the server has written it, so stopping the server
    right away can cut the end off."""
    deadline = time.monotonic() + timeout_s
    last, since = -1, time.monotonic()
    while time.monotonic() < deadline:
        size = path.stat().st_size if path.exists() else -1
        if size != last:
            last, since = size, time.monotonic()
        elif size > 0 and time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.05)


def _gone(pid: int) -> bool:
    """Whether `pid` has exited (reaped here if it is our child: Rerun's spawn starts the
    viewer as a child of this process, which would otherwise linger as a zombie)."""
    try:
        done, _ = os.waitpid(pid, os.WNOHANG)
        return done == pid
    except ChildProcessError:  # not our child
        try:
            os.kill(pid, 0)
            return False
        except ProcessLookupError:
            return True


def stop_pid(pid: int, timeout_s: float = 10.0) -> None:
    """Ctrl-C (the server then finishes its --save file), then SIGKILL if it lingers; for a
    process we did not start with Popen (a viewer started by Rerun's spawn)."""
    for sig in (signal.SIGINT, signal.SIGKILL):
        try:
            os.kill(pid, sig)
        except ProcessLookupError:
            _gone(pid)
            return
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if _gone(pid):
                return
            time.sleep(0.05)


class RerunServer:
    """`rerun --port P --save FILE` as our child process, in its own session."""

    def __init__(self, save: Path, log: Path) -> None:
        self.save = save
        self.port = free_port()
        self._log = open(log, "wb")  # noqa: SIM115 -- closed in stop()
        self.proc = subprocess.Popen(
            [rerun_binary(), "--port", str(self.port), "--save", str(save)],
            stdout=self._log,
            stderr=subprocess.STDOUT,
            env={**os.environ, "RERUN_APP_ONLY": "true"},
            start_new_session=True,
        )
        try:
            wait_listening(self.port, alive=lambda: self.proc.poll() is None)
        except BaseException:
            self.stop()
            raise

    @property
    def url(self) -> str:
        return viewer_url(self.port)

    def stop(self, sig: int = signal.SIGINT) -> None:
        """End the server (Ctrl-C, once what it received is written, lets it finish the --save
        file; SIGKILL is a crash); idempotent."""
        if self.proc.poll() is None:
            if sig == signal.SIGINT:
                settle(self.save)
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        self._log.close()


def read(path: Path) -> Recording:
    """A recording read back; a server's --save file has no footer (the reader warns)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return Recording(path)


def chunk_paths(path: Path) -> list[tuple[str, bool]]:
    """(entity path, is static) of every chunk, in stream order."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return [(c.entity_path, c.is_static) for c in rrc.RrdReader(path).stream()]


def same_data(a: Recording, b: Recording) -> list[str]:
    """Entity paths whose static or temporal data differ between two recordings (none: the
    same content, however it was chunked)."""
    paths = (set(a.entities) | set(b.entities)) - {"/__properties"}
    bad = []
    for p in sorted(paths):
        ea, eb = a.entities.get(p), b.entities.get(p)
        if ea is None or eb is None:
            bad.append(p)
            continue
        if ea.static != eb.static or ea.times != eb.times or dict(ea.temporal) != dict(eb.temporal):
            bad.append(p)
    return bad
