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
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from picksim.sim.recording.rerun_geometry import geom_archetype, quat_xyzw
from picksim.sim.world import World

TIMELINE = "sim_time"
DEFAULT_RATE_HZ = 30.0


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
    """Collects an episode's geometry, poses, scalars and events into one `.rrd` file."""

    def __init__(
        self,
        world: World,
        path: Path,
        rate_hz: float = DEFAULT_RATE_HZ,
        recording_id: str | None = None,
    ) -> None:
        self.world = world
        self.period = 1.0 / rate_hz
        self.rec = rr.RecordingStream("picksim", recording_id=recording_id)
        self.rec.save(str(path), default_blueprint=_blueprint())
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

    def planned_path(self, t: float, stage: str, points: np.ndarray, ok: bool = True) -> None:
        """A planned TCP path (N, 3), shown from the time it was planned."""
        self._plans += 1
        self.rec.set_time(TIMELINE, duration=t)
        color = [40, 200, 255] if ok else [255, 80, 40]
        self.rec.log(
            f"world/plans/{self._plans:03d}_{stage}",
            rr.LineStrips3D([np.asarray(points, dtype=np.float32)], colors=[color], radii=0.004),
        )

    def scalar(self, t: float, path: str, value: float) -> None:
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log(path, rr.Scalars(float(value)))

    def event(self, t: float, text: str, level: str = "INFO") -> None:
        self.rec.set_time(TIMELINE, duration=t)
        self.rec.log("events", rr.TextLog(text, level=level))

    def close(self) -> None:
        """Send the buffered columns and finish the file."""
        if self._times:
            times = rr.TimeColumn(TIMELINE, duration=np.array(self._times))
            pos = np.stack(self._pos)
            quat = quat_xyzw(np.stack(self._quat))
            for k, body in enumerate(self._moving):
                self.rec.send_columns(
                    self._paths[body],
                    indexes=[times],
                    columns=rr.Transform3D.columns(translation=pos[:, k], quaternion=quat[:, k]),
                )
            tcp = np.stack(self._tcp).astype(np.float32)
            self.rec.send_columns(
                "world/tcp",
                indexes=[times],
                columns=rr.Points3D.columns(positions=tcp).partition([1] * len(tcp)),
            )
            self.rec.log(
                "world/tcp/trace",
                rr.LineStrips3D([tcp], colors=[[255, 220, 0]], radii=0.002),
                static=True,
            )
            self.rec.send_columns(
                "plots/tracking_error",
                indexes=[times],
                columns=rr.Scalars.columns(scalars=np.asarray(self._err)),
            )
            q = np.stack(self._q)
            for k, name in enumerate(self.world.robot.joint_names):
                self.rec.send_columns(
                    f"plots/joints/{name}",
                    indexes=[times],
                    columns=rr.Scalars.columns(scalars=q[:, k]),
                )
        self.rec.flush()
        self.rec.disconnect()
