"""Every motion of the robot under MuJoCo's eye: the motion-safety layer of an episode.

Each motion (a planned arm path, a checked Cartesian line, a base drive) runs with a guard that
stops it at the first unexpected robot contact MuJoCo reports, or when a joint leaves its
command by more than TRACKING_TUBE_RAD (blocked or pushed off the checked path); the robot then
backs out along the samples it executed (they were free a moment ago). The executed arm motions
since the arm was last home are kept (`arm_history`): a start the planner finds in collision is
escaped by retracing them to the nearest configuration the planning model calls free.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import numpy as np

from picksim.planner.arm.path import path_length
from picksim.planner.arm.timing import Trajectory, time_parametrize
from picksim.planner.pick.base_path import SAME_POSE
from picksim.planner.pick.pick_planner import PAYLOAD_MARGIN_M, Payload, PickPlanner
from picksim.scenes.model import Fruit
from picksim.sim.episode.approach import LineResult, follow_path
from picksim.sim.episode.contact_monitor import ContactMonitor
from picksim.sim.episode.executor import Executor
from picksim.sim.episode.fruit_outcome import FruitOutcome
from picksim.sim.recording.recording import EpisodeRecorder
from picksim.sim.world import World

FREE_SPEED_SCALE = 1.0
"""Free arm motions are timed (TOPP-RA) at this fraction of the joint limits (the timing meets
them exactly at its sampled peaks: `planner.arm.timing`). Was 0.6: orchard seed 7001 at 1.0
ran its arm motions 25% faster (arm-only cycle 10.9 -> 8.8 s), with 12 mrad of largest
tracking error (tube: 50)."""
PAYLOAD_SNUG_M = PAYLOAD_MARGIN_M - 0.002
"""How much of the held fruit's margin a motion gives up when it starts inside it (and only
then): the fruit keeps 2 mm from the real obstacles instead of PAYLOAD_MARGIN_M. Shelf seeds
7000-7049: in 9 of 648 picks the drop started with the held fruit inside its margin in the
planning model (seed 7012: 0.4 mm inside, of the board under it; seed 7016: 5.6 mm), and there
was no start to plan from."""
BACK_OUT_SPEED_RAD_S = 0.5
"""Max-norm joint speed when retracing an executed motion (after a contact, or to escape)."""
TRACKING_TUBE_RAD = 0.05
"""A joint this far from its command (7 mrad is usual) has left the checked path (blocked or
pushed): the motion stops as at a contact."""

TURN_MIN_GAIN_RAD = 0.5
"""A motion's goal is taken a whole turn (2 pi) round on a joint, to the same placement nearer
where the arm is (`GuardedMotion.turned`), only where that saves more than this much of the
joint's travel. Shelf 14000 (sway 0.02): after a drop with wrist 2 at +1.57, home's wrist 2
(-1.57) is half a turn off either way; rounding took 4.71, to which the arm planner found no
path, where it found one to -1.57 at once. A turn that saves less is not worth leaving the
joints the stance search planned its paths for."""


def executed(traj: Trajectory, duration_s: float) -> np.ndarray:
    """The samples of `traj` up to the first one after `duration_s`: the part a motion stopped
    at `duration_s` executed, with the sample it was heading for."""
    return traj.positions[: int(np.searchsorted(traj.times, duration_s, "right")) + 1]


def backs_out(stopped_by: str) -> bool:
    """Whether a motion's stop is one the arm backs out of: an unexpected contact, or the
    tracking error leaving its tube (`GuardedMotion.guard`)."""
    return stopped_by.startswith(("contact:", "tracking:"))


class GuardedMotion:
    """The motions of one episode's robot (see the module docstring); `others()` gives the
    fruit that are obstacles now, `event(text, level)` logs to the recording."""

    def __init__(
        self,
        world: World,
        data,
        executor: Executor,
        contacts: ContactMonitor,
        planner: PickPlanner,
        others: Callable[[], list[Fruit]],
        event: Callable[..., None],
        recorder: EpisodeRecorder | None,
    ) -> None:
        self.world, self.data, self.exec, self.contacts = world, data, executor, contacts
        self.robot = world.robot
        self.planner, self.others, self.event, self.recorder = planner, others, event, recorder
        self.arm_history: list[np.ndarray] = []
        """Commanded arm joint samples of every motion since the arm was last at home, oldest
        first: retraced newest-first, they lead home through configurations that were free."""
        self.held_from = 0
        """The first `arm_history` motion made with the fruit now in the cup (`escape`)."""
        self.contact_stops = 0
        self.escapes = 0
        self.base_drives = 0  # drives executed (not the stances where the base stayed)
        self.tracking_error_max = 0.0

    def turned(self, arm_goal: np.ndarray, arm_from: np.ndarray | None = None) -> np.ndarray:
        """`arm_goal` with each joint a whole turn round where that reaches the same
        placement more than TURN_MIN_GAIN_RAD nearer `arm_from` (where the arm is, by default):
        `Robot.arm_turned_toward`. A drop leaves the pan near +-pi (the bin is behind the
        mount), and a pre-grasp taken nearest home can sit a needless turn of the pan or a
        wrist away from it: orchard 10041, 8 of its 57 free arm motions went a turn round."""
        here = self.exec.q()[self.robot.arm_slice] if arm_from is None else arm_from
        return self.robot.arm_turned_toward(arm_goal, here, TURN_MIN_GAIN_RAD)

    def home_here(self) -> np.ndarray:
        """Home's arm joints, `turned` toward where the arm is: the arm's way home."""
        return self.turned(self.planner.home)

    def guard(self, extra=None):
        """A stop test for one motion: the first unexpected robot contact (MuJoCo's) ends it
        ("contact: ..."), and so does a tracking error past TRACKING_TUBE_RAD ("tracking:
        ...": the robot left the checked path), unless the motion started in contact (an
        escape must be allowed to move); `extra()` may give another reason to stop. Both
        stops are backed out of (`backs_out`)."""
        armed = self.contacts.last_hit is None
        adr = self.world.qpos_adr

        def stop(*_args) -> str:
            if armed and self.contacts.last_hit is not None:
                mine, other = self.contacts.last_hit
                return f"contact: {mine} touched {other}"
            err = float(np.max(np.abs(self.data.qpos[adr] - self.exec.target)))
            if armed and err > TRACKING_TUBE_RAD:
                return f"tracking: error {err:.3f} rad, the robot left the checked path"
            return extra() if extra is not None else ""

        return stop

    def retrace(self, samples: np.ndarray) -> float:
        """Drive the arm back along commanded samples (M, 6), given in the order they were
        executed and driven in reverse: every one is a configuration the arm held moments ago.
        Returns the time it took."""
        if len(samples) < 2:
            return 0.0
        path = np.tile(self.exec.target, (len(samples), 1))
        path[:, self.robot.arm_slice] = samples[::-1]
        span = float(np.abs(np.diff(samples, axis=0)).max(axis=1).sum())
        res = follow_path(self.exec, path, max(span / BACK_OUT_SPEED_RAD_S, 0.2))
        return res.duration_s

    def back_out(self, samples: np.ndarray, why: str, outcome: FruitOutcome) -> None:
        """After an unexpected contact or a tracking stop (`backs_out`): the motion stopped;
        go back the way it came."""
        self.contact_stops += 1
        self.event(f"{outcome.name}: {why}; backing out along the executed path", "WARN")
        outcome.arm_time_s += self.retrace(samples)

    def run(self, traj: Trajectory, joints: np.ndarray, stop=None):
        res = self.exec.follow(traj, joints, stop=stop)
        self.tracking_error_max = max(self.tracking_error_max, res.tracking_error_max)
        return res

    def arm_traj(self, path: np.ndarray, scale: float, checker=None) -> Trajectory:
        arm = self.robot.arm_slice
        lim = self.robot.limits
        return time_parametrize(
            path, lim.velocity[arm] * scale, lim.acceleration[arm] * scale, checker=checker
        )

    def move_arm(
        self,
        goal: np.ndarray,
        outcome: FruitOutcome,
        target: Fruit | None,
        stage: str,
        payload: Payload | None = None,
        effort: int = 1,
    ) -> str:
        """Plan (on `effort` x the usual budget) and execute a free arm motion; on an unexpected
        contact stop and back out. A start the planner finds in collision is escaped first
        (`_escape`)."""
        q = self.exec.q()
        plan = self.planner.arm_path(q, goal, self.others(), target, payload, effort)
        if "start is in collision" in plan.reason and self.escape(target, payload, outcome):
            q = self.exec.q()
            plan = self.planner.arm_path(q, goal, self.others(), target, payload, effort)
        if "start is in collision" in plan.reason and payload is not None:
            # The fruit came off its stem within its clearance margin of something (a shelf
            # board under it): every motion it made with the arm is in there too, so there is
            # nothing to retrace. Plan this motion with the fruit's margin cut to 2 mm.
            snug = dataclasses.replace(payload, radius=payload.radius - PAYLOAD_SNUG_M)
            retry = self.planner.arm_path(q, goal, self.others(), target, snug, effort)
            if retry.solved:
                self.event(f"{stage}: the held fruit is inside its margin; planned with 2 mm")
                plan, payload = retry, snug
        t = float(self.data.time)
        if self.recorder is not None:
            self.recorder.scalar(t, f"plots/planning_s/{stage}", plan.stats.total_seconds)
        if not plan.solved:
            return f"{stage}: arm planning failed ({plan.status.value}: {plan.reason})"
        full = np.tile(q, (len(plan.waypoints), 1))
        full[:, self.robot.arm_slice] = plan.waypoints
        if self.recorder is not None:
            self.recorder.planned_path(t, stage, self.tcp_points(full))
        outcome.joint_path_rad += path_length(plan.waypoints)
        self.event(
            f"{stage}: arm path of {len(plan.waypoints)} waypoints, "
            f"{path_length(plan.waypoints):.2f} rad, planned in "
            f"{plan.stats.total_seconds * 1e3:.0f} ms"
        )
        checker = self.planner.arm_checker(q, self.others(), target, payload=payload)
        traj = self.arm_traj(plan.waypoints, FREE_SPEED_SCALE, checker)
        res = self.run(traj, self.arm_idx(), stop=self.guard())
        outcome.arm_time_s += res.duration_s
        done = executed(traj, res.duration_s)
        if res.stopped_by:
            self.back_out(done, f"{stage}: {res.stopped_by}", outcome)
            return f"{stage}: stopped, {res.stopped_by}"
        self.arm_history.append(done)
        return ""

    def escape(self, target: Fruit | None, payload: Payload | None, out: FruitOutcome) -> bool:
        """The arm is where the planning model (margins included) calls it in collision, e.g.
        with a fruit in the cup next to a branch: retrace the executed motions, newest first,
        to the nearest commanded configuration the model finds free. Returns whether one was
        reached (the retraced samples leave the history). With a `payload`, only the motions
        made holding it (`held_from` on) are retraced: the ones before it took the fruit
        were free without it (shelf seed 9303: retracing the pre-grasp motion dragged a held
        orange 4 cm into a shelf panel)."""
        q = self.exec.q()
        checker = self.planner.arm_checker(q, self.others(), target, payload=payload)
        trail = []
        first = 0 if payload is None else min(self.held_from, len(self.arm_history))
        for k in range(len(self.arm_history) - 1, first - 1, -1):
            samples = self.arm_history[k]
            ok = checker.valid(samples)
            free = np.flatnonzero(ok)
            if len(free):
                j = int(free[-1])
                trail.append(samples[j:])
                self.arm_history[k:] = [samples[: j + 1]]
                self.escapes += 1
                path = np.vstack(trail[::-1])  # in the order executed
                self.event(f"escape: retracing {len(path)} samples to a free configuration")
                out.arm_time_s += self.retrace(path)
                return True
            trail.append(samples)
        return False

    def follow_line(self, path, duration, outcome, stop=None, retarget=None, **kw) -> LineResult:
        res = follow_path(self.exec, path, duration, stop=self.guard(stop), retarget=retarget, **kw)
        outcome.arm_time_s += res.duration_s
        return res

    def drive(
        self, base_goal: np.ndarray, outcome: FruitOutcome, payload: Payload | None = None
    ) -> str:
        """The base to `base_goal`, the arm at home (holding `payload`, checked with it)."""
        q = self.exec.q()
        if np.max(np.abs(np.asarray(base_goal)[:3] - q[:3])) < SAME_POSE:
            return ""  # a stance where the base stands (`find_stay_stance`)
        plan = self.planner.base_path(q, base_goal, self.others(), payload)
        if self.recorder is not None:
            self.recorder.scalar(
                float(self.data.time), "plots/planning_s/base", plan.stats.total_seconds
            )
        if not plan.solved:
            return f"base planning failed ({plan.status.value}: {plan.reason})"
        lim = self.robot.limits
        base = self.robot.base_slice
        traj = self.drive_traj(q, plan.waypoints, payload)
        traj = Trajectory(
            traj.times, traj.positions[:, base], traj.velocities[:, base], traj.method
        )
        self.event(f"base: path of {len(plan.waypoints)} waypoints, {traj.duration:.1f} s")
        if self.recorder is not None:
            pts = np.column_stack([plan.waypoints[:, :2], np.full(len(plan.waypoints), 0.05)])
            self.recorder.planned_path(float(self.data.time), "base", pts)
        self.base_drives += 1
        res = self.run(traj, np.arange(3), stop=self.guard())
        if res.stopped_by:
            self.contact_stops += 1
            done = executed(traj, res.duration_s)
            self.event(f"base: {res.stopped_by}; backing out along the driven path", "WARN")
            if len(done) > 1:
                back = time_parametrize(done[::-1], lim.velocity[base], lim.acceleration[base])
                self.run(back, np.arange(3))
            return f"base: stopped, {res.stopped_by}"
        return ""

    def drive_traj(
        self, q: np.ndarray, waypoints: np.ndarray, payload: Payload | None = None
    ) -> Trajectory:
        """The base path `waypoints` (K, 3) timed within the base's limits, every joint of the
        trajectory given (the arm held at q's) and the timed path re-checked whole-body (with
        the `payload` in the cup, if any)."""
        lim, base = self.robot.limits, self.robot.base_slice
        full = np.tile(q, (len(waypoints), 1))
        full[:, base] = waypoints
        held = np.full(self.robot.nq - 3, 1e3)  # the arm does not move on the drive's path
        checker = self.planner.whole_body_checker(self.others(), None, payload)
        return time_parametrize(full, np.r_[lim.velocity[base], held],
                                np.r_[lim.acceleration[base], held], checker=checker)  # fmt: skip

    def tcp_points(self, qs: np.ndarray) -> np.ndarray:
        data = self.robot.model.createData()
        return np.array([self.robot.tcp_pose(q, data).translation for q in qs])

    def arm_idx(self) -> np.ndarray:
        return np.arange(self.robot.nq)[self.robot.arm_slice]
