"""Execute timed joint trajectories in MuJoCo with the position servos.

Each physics step commands q_des + (kv / kp) * qd_des: a position servo with damping kv lags a
moving target by (kv / kp) * qd, so adding that term makes it track (DESIGN.md). Gravity is
compensated by the bodies' `gravcomp`. Every step also feeds the contact monitor, the stem
monitor and the recorder, so nothing that happens between plans goes unseen.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np

from picksim.planner.arm.timing import Trajectory
from picksim.sim.episode.contact_monitor import ContactMonitor
from picksim.sim.episode.stem_monitor import StemMonitor
from picksim.sim.recording.recording import EpisodeRecorder
from picksim.sim.world import World

SETTLE_S = 0.15
"""The longest the servos get at the end of a trajectory to settle on its last point..."""
SETTLED_RAD = 0.002
SETTLED_RAD_S = 0.02
"""...they have settled when every joint moved is within SETTLED_RAD of its command and
slower than SETTLED_RAD_S (the motion then ends there: the fixed SETTLE_S hold was dead time
after most motions)."""


@dataclass
class FollowResult:
    completed: bool
    duration_s: float
    tracking_error_max: float
    """Largest |q - q_des| over the trajectory's joints (rad or m), settle time excluded."""
    stopped_by: str = ""


class Executor:
    """Steps one world's data; holds every joint not being moved at its last target."""

    def __init__(
        self,
        world: World,
        data: mujoco.MjData,
        contacts: ContactMonitor,
        stems: StemMonitor,
        recorder: EpisodeRecorder | None = None,
    ) -> None:
        self.world = world
        self.data = data
        self.contacts = contacts
        self.stems = stems
        self.recorder = recorder
        self.hooks: list[Callable[[mujoco.MjData], None]] = []
        """Called before every physics step (e.g. the sway driver moving stem anchors)."""
        model = world.model
        acts = world.actuator_ids
        kp = model.actuator_gainprm[acts, 0]
        kv = -model.actuator_biasprm[acts, 2]
        self.lead = kv / kp
        self.target = data.qpos[world.qpos_adr].copy()
        self.tcp_path_m = 0.0
        """Length of the path the TCP has travelled in the world (executed, not planned)."""
        self._tcp_last = data.site_xpos[world.tcp_site].copy()

    def q(self) -> np.ndarray:
        return self.data.qpos[self.world.qpos_adr].copy()

    def command(self, q_des: np.ndarray, qd_des: np.ndarray) -> None:
        self.target = q_des
        self.data.ctrl[self.world.actuator_ids] = q_des + self.lead * qd_des

    def step(self) -> None:
        for hook in self.hooks:
            hook(self.data)
        mujoco.mj_step(self.world.model, self.data)
        tcp = self.data.site_xpos[self.world.tcp_site]
        moved = tcp - self._tcp_last
        self.tcp_path_m += math.sqrt(moved.dot(moved))  # np.linalg.norm's numbers, less overhead
        self._tcp_last = tcp.copy()
        self.contacts.update(self.data)
        self.stems.update(self.data)
        if self.recorder is not None:
            self.recorder.step(self.data)

    def follow(
        self,
        traj: Trajectory,
        joints: np.ndarray,
        stop: Callable[[mujoco.MjData], str] | None = None,
        settle_s: float = SETTLE_S,
    ) -> FollowResult:
        """Track `traj` on the robot joints `joints` (indices into the robot's joint order).

        `stop(data)` is asked every step; a non-empty string ends the motion early (the robot
        then holds where it is) and is returned as `stopped_by`."""
        dt = self.world.model.opt.timestep
        t0 = self.data.time
        worst = 0.0
        n = int(np.ceil(traj.duration / dt))
        steps = n + int(settle_s / dt)
        q_path, qd_path = traj.at_times((np.arange(steps) + 1) * dt)
        for k in range(steps):
            q_des = self.target.copy()
            qd_des = np.zeros_like(q_des)
            q_des[joints] = q_path[k]
            if k < n:
                qd_des[joints] = qd_path[k]
            self.command(q_des, qd_des)
            self.step()
            if k < n:
                err = np.abs(self.data.qpos[self.world.qpos_adr[joints]] - q_des[joints]).max()
                worst = max(worst, float(err))
                if self.recorder is not None:
                    self.recorder.tracking_error = float(err)
            reason = stop(self.data) if stop is not None else ""
            if reason:
                self.command(self.q(), np.zeros(len(self.target)))
                return FollowResult(False, self.data.time - t0, worst, reason)
            if k >= n and self.settled(joints):
                break
        return FollowResult(True, self.data.time - t0, worst)

    def hold(self, seconds: float) -> None:
        self.command(self.target, np.zeros(len(self.target)))
        for _ in range(int(round(seconds / self.world.model.opt.timestep))):
            self.step()

    def settle(self, max_s: float = SETTLE_S) -> float:
        """Hold the command until every joint is within SETTLED_RAD of it, at most `max_s`
        (after a jolt: a stem that gave way under the pull); the time it took."""
        self.command(self.target, np.zeros(len(self.target)))
        t0 = float(self.data.time)
        every = np.arange(len(self.target))
        for _ in range(int(round(max_s / self.world.model.opt.timestep))):
            if self.settled(every):
                break
            self.step()
        return float(self.data.time) - t0

    def settled(self, joints: np.ndarray) -> bool:
        """Joints `joints` (robot order) on their command and at rest (SETTLED_RAD(_S))."""
        err = self.data.qpos[self.world.qpos_adr[joints]] - self.target[joints]
        speed = self.data.qvel[self.world.dof_adr[joints]]
        return bool(np.max(np.abs(err)) < SETTLED_RAD and np.max(np.abs(speed)) < SETTLED_RAD_S)
