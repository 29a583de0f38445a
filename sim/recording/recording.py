"""Record an episode to a Rerun `.rrd` file.

Entity paths (stable; tests and users rely on them):
- `world/<name>`                static scene geoms (obstacles, floor, bins), logged once;
- `world/fruit/<fruit>`         fruit body pose over time; its sphere under `.../geom`;
- `robot/<body>`                robot body pose over time; its geoms under `robot/<body>/<geom>`;
- `world/tcp`                   the executed TCP position over time (`.../trace`: its whole path);
- `world/plans/<k>_<stage>`     each planned TCP path, logged when it was planned;
- `plots/joints/<joint>`        joint positions (rad or m) over time;
- `plots/tracking_error`        largest joint tracking error (rad) over time;
- `plots/planning_s/<stage>`    planning seconds of each stage, when it ran;
- `events`                      text log of what happened.
All time-varying data is on the `sim_time` timeline (a duration), buffered per step and sent
with `send_columns` when the recording closes.

Live viewing (`picksim run --connect/--spawn`): the same stream also goes to a Rerun gRPC server
or viewer (`set_sinks(GrpcSink, FileSink)`: one recording, two sinks); the buffered columns are
then also sent every `LIVE_PERIOD_S` of wall time, so the viewer follows the episode (the file
holds the same data in more, smaller chunks). A file-only recorder (no `live_url`) is unchanged:
`save()`, everything sent at close, no network.
"""

from __future__ import annotations

import socket
import sys
import time
from importlib.util import find_spec
from pathlib import Path
from urllib.parse import urlsplit

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from picksim.sim.errors import InputError
from picksim.sim.recording.defaults import (  # noqa: F401 (the recording's own defaults)
    DEFAULT_RATE_HZ,
    DEFAULT_VIEWER_PORT,
    DEFAULT_VIEWER_URL,
)
from picksim.sim.recording.rerun_geometry import geom_archetype, quat_xyzw
from picksim.sim.world import World

TIMELINE = "sim_time"
LIVE_PERIOD_S = 0.5
"""While streaming live, buffered samples are sent every this many wall-clock seconds (one send
is ~40 `send_columns` calls, ~20 ms here: much more often would slow the episode down)."""
LIVE_FLUSH_TIMEOUT_S = 30.0
"""At close, how long to wait for the live sink to take the rest of the stream."""
CONNECT_TIMEOUT_S = 3.0


def entity_name(text: str) -> str:
    """`text` as one part of a Rerun entity path: whitespace becomes "_"."""
    return "_".join(text.split())


def stream_url(text: str) -> str:
    """`text` if Rerun's own parser accepts it as a gRPC proxy URL (`rerun+http://HOST:PORT/proxy`,
    `rerun+https://`, `rerun://`); ValueError with its one-line reason otherwise."""
    try:
        rr.GrpcSink(text)
    except (RuntimeError, ValueError) as exc:
        raise ValueError(str(exc).strip().splitlines()[0]) from None
    return text


def viewer_url(port: int) -> str:
    """The gRPC URL of a viewer listening on this machine at `port`."""
    return f"rerun+http://127.0.0.1:{port}/proxy"


def check_reachable(
    url: str,
    what: str = "a Rerun viewer or server",
    hint: str = "start one with `rerun`, or use --spawn",
) -> None:
    """Raise InputError (one line) unless something accepts TCP connections at `url`'s host and
    port: a quick check before an episode starts, so that a wrong address fails at once instead
    of after the Rerun SDK's own connect timeout."""
    parts = urlsplit(url)
    port = parts.port or (DEFAULT_VIEWER_PORT if parts.scheme == "rerun+http" else 443)
    try:
        socket.create_connection((parts.hostname, port), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as exc:
        why = exc.strerror or str(exc) or type(exc).__name__
        raise InputError(f"cannot reach {what} at {url}: {why} ({hint})") from None


def _viewer_executable() -> str | None:
    """The `rerun` binary bundled with the installed SDK (same version), else None: then Rerun's
    spawn looks for `rerun` on PATH."""
    spec = find_spec("rerun_cli")
    if spec is None or spec.origin is None:
        return None
    exe = Path(spec.origin).with_name("rerun")
    return str(exe) if exe.is_file() else None


def spawn_viewer(port: int = DEFAULT_VIEWER_PORT) -> str:
    """Start a Rerun Viewer listening on `port` with Rerun's own `spawn` (a viewer already
    listening there is reused) and return its gRPC URL. Raises InputError (one line) when it
    cannot start or does not listen (e.g. no display)."""
    rec = rr.RecordingStream("picksim")  # spawn wants an enabled stream; nothing is logged to it
    try:
        rr.spawn(port=port, connect=False, recording=rec, executable_path=_viewer_executable())
    except RuntimeError as exc:
        first = str(exc).strip().splitlines()[0]
        raise InputError(f"cannot spawn a Rerun Viewer: {first}") from None
    url = viewer_url(port)
    hint = "no display? or run `rerun` where there is one and use --connect"
    check_reachable(url, "the spawned Rerun Viewer", hint)
    return url


def _blueprint() -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Spatial3DView(name="scene", origin="/"),
            rrb.Vertical(
                rrb.TimeSeriesView(name="joints", origin="/plots/joints"),
                rrb.TimeSeriesView(name="tracking error (rad)", origin="/plots/tracking_error"),
                rrb.TimeSeriesView(name="planning time (s)", origin="/plots/planning_s"),
                rrb.TextLogView(name="events", origin="/events"),
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


class EpisodeRecorder:
    """Collects an episode's geometry, poses, scalars and events into one `.rrd` file and, with
    `live_url`, streams the same recording to a Rerun viewer/server at that gRPC URL too
    (`path` None: the stream only)."""

    def __init__(
        self,
        world: World,
        path: Path | None,
        rate_hz: float = DEFAULT_RATE_HZ,
        recording_id: str | None = None,
        live_url: str | None = None,
    ) -> None:
        if path is None and live_url is None:
            raise ValueError("EpisodeRecorder needs a path, a live_url or both")
        self.world = world
        self.period = 1.0 / rate_hz
        self.path = path
        self.live_url = live_url
        self.live_error: str | None = None
        """Why the live stream failed (set at close), or None."""
        self.rec = rr.RecordingStream("picksim", recording_id=recording_id)
        if live_url is None:
            self.rec.save(str(path), default_blueprint=_blueprint())
        else:
            sinks = [rr.GrpcSink(live_url), *([rr.FileSink(str(path))] if path else [])]
            self.rec.set_sinks(*sinks, default_blueprint=_blueprint())
        self._sent = 0
        self._next_send = time.perf_counter() + LIVE_PERIOD_S
        model = world.model
        self._moving = [b for b in range(1, model.nbody) if model.body_weldid[b] != 0]
        self._paths = {b: self._body_path(b) for b in self._moving}
        self._times: list[float] = []
        self._pos: list[np.ndarray] = []
        self._quat: list[np.ndarray] = []
        self._q: list[np.ndarray] = []
        self._tcp: list[np.ndarray] = []
        self._err: list[float] = []
        self._next_t = 0.0
        self._plans = 0
        self.tracking_error = 0.0
        """Set by the executor each step; sampled at the log rate."""

    def _body_path(self, body: int) -> str:
        name = self.world.model.body(body).name
        if body in self.world.robot_body_ids:
            return f"robot/{name}"
        return f"world/{name}"  # fruit bodies are named "fruit/<name>"

    def log_static(self) -> None:
        """Every geom once: world geoms in place, moving bodies' geoms in their body frame."""
        model = self.world.model
        self.rec.log("/", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g in range(model.ngeom):
            shape = geom_archetype(model, g)
            if shape is None:
                continue
            body = int(model.geom_bodyid[g])
            name = model.geom(g).name or f"geom_{g}"
            if body in self._paths:
                path = f"{self._paths[body]}/{name.split('/')[-1]}"
            else:
                path = f"world/{name}"
            pose = rr.Transform3D(
                translation=model.geom_pos[g], quaternion=quat_xyzw(model.geom_quat[g])
            )
            self.rec.log(path, pose, shape, static=True)

    def step(self, data: mujoco.MjData) -> None:
        """Buffer body poses and joint positions if a log period has passed."""
        if data.time + 1e-9 < self._next_t:
            return
        self._next_t += self.period
        self._times.append(float(data.time))
        self._pos.append(data.xpos[self._moving].copy())
        self._quat.append(data.xquat[self._moving].copy())
        self._q.append(data.qpos[self.world.qpos_adr].copy())
        self._tcp.append(data.site_xpos[self.world.tcp_site].copy())
        self._err.append(self.tracking_error)
        self._live_tick()

    def _live_tick(self) -> None:
        """While streaming live: send what is buffered once `LIVE_PERIOD_S` has passed."""
        if self.live_url is not None and time.perf_counter() >= self._next_send:
            self._send_pending(final=False)
            self._next_send = time.perf_counter() + LIVE_PERIOD_S

    def planned_path(self, t: float, stage: str, points: np.ndarray, ok: bool = True) -> None:
        """A planned TCP path (N, 3), shown from the time it was planned."""
        self._plans += 1
        self.rec.set_time(TIMELINE, duration=t)
        color = [40, 200, 255] if ok else [255, 80, 40]
        self.rec.log(
            f"world/plans/{self._plans:03d}_{entity_name(stage)}",
            rr.LineStrips3D([np.asarray(points, dtype=np.float32)], colors=[color], radii=0.004),
        )

    def scalar(self, t: float, path: str, value: float) -> None:
        """`value` at `path`; a path part with spaces (a stage "drop from home") gets "_"
        for them, as Rerun wants its entity paths (it warned and escaped them)."""
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log("/".join(entity_name(p) for p in path.split("/")), rr.Scalars(float(value)))

    def event(self, t: float, text: str, level: str = "INFO") -> None:
        self._live_tick()  # after a long planning step, the motion before it goes out first
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log("events", rr.TextLog(text, level=level))

    def _send_pending(self, final: bool) -> None:
        """Send the buffered samples not sent yet (all of them for a file-only recorder, which
        sends only at close); `final` also logs the whole TCP trace."""
        k0 = self._sent
        if k0 < len(self._times):
            times = rr.TimeColumn(TIMELINE, duration=np.array(self._times[k0:]))
            pos = np.stack(self._pos[k0:])
            quat = quat_xyzw(np.stack(self._quat[k0:]))
            for k, body in enumerate(self._moving):
                self.rec.send_columns(
                    self._paths[body],
                    indexes=[times],
                    columns=rr.Transform3D.columns(translation=pos[:, k], quaternion=quat[:, k]),
                )
            tcp = np.stack(self._tcp[k0:]).astype(np.float32)
            self.rec.send_columns(
                "world/tcp",
                indexes=[times],
                columns=rr.Points3D.columns(positions=tcp).partition([1] * len(tcp)),
            )
            if final:
                self._log_trace()
            self.rec.send_columns(
                "plots/tracking_error",
                indexes=[times],
                columns=rr.Scalars.columns(scalars=np.asarray(self._err[k0:])),
            )
            q = np.stack(self._q[k0:])
            for k, name in enumerate(self.world.robot.joint_names):
                self.rec.send_columns(
                    f"plots/joints/{name}",
                    indexes=[times],
                    columns=rr.Scalars.columns(scalars=q[:, k]),
                )
            self._sent = len(self._times)
        elif final and self._times:  # every sample went out live; the trace is still due
            self._log_trace()

    def _log_trace(self) -> None:
        tcp = np.stack(self._tcp).astype(np.float32)
        self.rec.log(
            "world/tcp/trace",
            rr.LineStrips3D([tcp], colors=[[255, 220, 0]], radii=0.002),
            static=True,
        )

    def close(self) -> None:
        """Send the buffered columns and finish the file. A live stream that failed (viewer
        closed, server gone) is a one-line warning on stderr: the file is still complete."""
        self._send_pending(final=True)
        if self.live_url is None:
            self.rec.flush()
        else:
            try:
                self.rec.flush(timeout_sec=LIVE_FLUSH_TIMEOUT_S)
            except RuntimeError as exc:
                lines = str(exc).strip().splitlines()
                self.live_error = lines[0] if lines else type(exc).__name__
                kept = "; the recording file is complete" if self.path is not None else ""
                sys.stderr.write(
                    f"picksim: warning: live stream to {self.live_url} dropped "
                    f"({self.live_error}){kept}\n"
                )
        self.rec.disconnect()
