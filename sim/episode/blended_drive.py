"""A base drive with the arm's motions blended in: the arm folds home from where the last drop
left it while the base starts, and unfolds to the next pre-grasp while the base arrives.

Done one after another, those motions add ~1 s (home) and ~1.5 s (pre-grasp) to every drive of
an orchard episode. Blended, each is timed as planned (TOPP-RA within the joint limits) and
shifted in time: the fold starts with the drive, the unfold ends with it (or the drive waits
for the arm when the arm needs longer). What is executed is what was checked: the arm paths
are planned as every arm motion is (the fold at the start's base pose, the unfold at the
goal's, so the arm never touches its own base and bin on them), and every sample of the
combined nine-joint motion, 10 ms apart, is checked by the whole-body checker that judges
drives (arm spheres and hull pads against the world at the base pose of that moment, the
chassis against the floor), edge by edge at the arm planner's step (`CHECK_STEP`). When the
check fails, the unfold starts later, with less of it run while the base still moves
(`UNFOLD_OVERLAPS`); when none checks free, the unfold is done after the drive (and then the
fold before it): the old sequence.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from picksim.planner.arm.path import path_length
from picksim.planner.arm.timing import Trajectory, time_parametrize
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick.base_path import EDGE_RESOLUTION
from picksim.sim.episode.fruit_outcome import FruitOutcome
from picksim.sim.episode.guarded_motion import FREE_SPEED_SCALE, GuardedMotion, executed

UNFOLD_OVERLAPS = (1.0, 0.6, 0.3)
"""Fractions of the unfold run while the base is still driving, tried in turn until the
combined motion checks free: all of it (it ends with the drive), then later starts. At the
Ridgeback's speeds the unfold alongside the whole end of the drive failed the check on 5 of
21 drives of orchard seeds 0 and 8901 (the arm reaching into the tree before the base has
arrived), and each then ran after the drive, ~1 s more per drive."""
CHECK_STEP = min(EDGE_RESOLUTION, DEFAULT_EDGE_RESOLUTION_RAD)
"""The combined motion is checked at the finer of the base planner's step (m, rad) and the arm
planner's (rad): every joint, base or arm, moves at most this much between checked samples."""


@dataclass(frozen=True)
class Blend:
    """A drive with the arm motions that go with it: `fold` (from the arm's start to the pose
    it drives in, home unless `blend` is given another; or None) and `unfold` (from there to
    the goal's pre-grasp, or None), their arm paths' lengths."""

    trajectory: Trajectory
    fold: Trajectory | None
    unfold: Trajectory | None
    plans: dict[str, np.ndarray]
    """The planned paths as full configurations, by stage ("base", "home", "pregrasp"):
    what the recording shows."""
    arm_rad: float
    """The arm paths' joint-space length."""

    @property
    def arm_s(self) -> float:
        """How long the arm moves (fold and unfold)."""
        return sum(m.duration for m in (self.fold, self.unfold) if m is not None)


def _arm_leg(motion: GuardedMotion, start: np.ndarray, goal: np.ndarray,
             others: list) -> tuple[Trajectory, np.ndarray] | None:  # fmt: skip
    """An arm motion from full configuration `start` to arm joints `goal`, planned and timed
    as every arm motion (base held at start's), with its path as full configurations; None
    when no path is planned."""
    plan = motion.planner.arm_path(start, goal, others, None)
    if not plan.solved:
        return None
    checker = motion.planner.arm_checker(start, others, None)
    path = np.tile(start, (len(plan.waypoints), 1))
    path[:, motion.robot.arm_slice] = plan.waypoints
    return motion.arm_traj(plan.waypoints, FREE_SPEED_SCALE, checker), path


def _arm_at(fold: Trajectory | None, unfold: Trajectory | None, travel: np.ndarray,
            t: np.ndarray, begin: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Arm positions and velocities at times t: the fold from 0, `travel` (home, or the pose
    the arm drives in), the unfold from `begin` on (held at its end after it)."""
    q = np.tile(travel, (len(t), 1))
    qd = np.zeros_like(q)
    if fold is not None:
        k = np.flatnonzero(t < fold.duration)
        q[k], qd[k] = fold.at_times(t[k])
    if unfold is not None:
        k = np.flatnonzero(t > begin)
        q[k], qd[k] = unfold.at_times(t[k] - begin)
    return q, qd


def timeline(drive_s: float, fold_s: float, unfold_s: float | None,
             overlap: float) -> tuple[float, float]:  # fmt: skip
    """When the unfold begins and when the blended motion ends: the fold runs from the
    start (0 s long when there is none); the unfold starts once the fold is done and no
    sooner than `overlap` of it before the drive ends; the motion ends with the later of the
    drive and the unfold (or the fold, with no unfold)."""
    if unfold_s is None:
        return 0.0, max(drive_s, fold_s)
    begin = max(fold_s, drive_s - overlap * unfold_s)
    return begin, max(drive_s, begin + unfold_s)


def blend(
    motion: GuardedMotion,
    q: np.ndarray,
    base_goal: np.ndarray,
    pregrasp: np.ndarray | None,
    travel: np.ndarray | None = None,
    overlaps: tuple[float, ...] = UNFOLD_OVERLAPS,
) -> Blend | None:
    """The drive from q to `base_goal` with the fold (when the arm is not at `travel`, the arm
    joints it drives in: home unless given) and, when `pregrasp` (arm joints) is given, the
    unfold to it, starting as early as `overlaps` allow (home and the pre-grasp each taken at
    the 2 pi equivalents nearest where the arm comes from: `GuardedMotion.turned`); None
    when a path cannot be planned or the combined motion fails the whole-body check. The
    base path is the one planned with the arm home (the stance search's); the combined check
    judges it with the arm where it really is."""
    robot, planner = motion.robot, motion.planner
    arm, base = robot.arm_slice, robot.base_slice
    if travel is None:  # home, at the 2 pi equivalents nearest the arm (the same placement)
        travel = motion.turned(planner.home, q[arm])
    travel = np.asarray(travel, dtype=float)
    if pregrasp is not None:  # and the pre-grasp at those nearest where the arm drives
        pregrasp = motion.turned(pregrasp, travel)
    others = motion.others()
    folded = np.asarray(q, dtype=float).copy()
    folded[arm] = planner.home
    plan = planner.base_path(folded, base_goal, others)  # the plan the stance search made
    if not plan.solved or len(plan.waypoints) < 2:
        return None
    drive = motion.drive_traj(folded, plan.waypoints)
    driving = folded.copy()  # the robot as it drives: the arm at `travel`
    driving[arm] = travel
    path = np.tile(driving, (len(plan.waypoints), 1))
    path[:, base] = plan.waypoints
    plans, arm_rad, legs = {"base": path}, 0.0, {}
    at_goal = driving.copy()
    at_goal[base] = base_goal
    todo = {"home": (q, travel) if np.max(np.abs(q[arm] - travel)) > 1e-9 else None,
            "pregrasp": (at_goal, pregrasp) if pregrasp is not None else None}  # fmt: skip
    for stage, ends in todo.items():
        if ends is None:
            continue
        leg = _arm_leg(motion, ends[0], ends[1], others)
        if leg is None:
            return None
        legs[stage], plans[stage] = leg
        arm_rad += path_length(leg[1][:, arm])
    fold, unfold = legs.get("home"), legs.get("pregrasp")
    folded_at = fold.duration if fold is not None else 0.0
    whole = planner.whole_body_checker(others, None)
    unfold_s = unfold.duration if unfold is not None else None
    for overlap in overlaps if unfold is not None else (1.0,):
        begin, total = timeline(drive.duration, folded_at, unfold_s, overlap)
        n = max(2, int(np.ceil(total / 0.01)) + 1)
        t = np.linspace(0.0, total, n)
        pos, vel = drive.at_times(t)
        pos[:, arm], vel[:, arm] = _arm_at(fold, unfold, travel, t, begin)
        if np.all(whole.edges_valid(pos[:-1], pos[1:], CHECK_STEP)):
            return Blend(Trajectory(t, pos, vel, "blended"), fold, unfold, plans, arm_rad)
    return None


def run_blend(motion: GuardedMotion, b: Blend, out: FruitOutcome) -> str:
    """Execute a blended drive under the guard; on a stop, back out along the executed samples
    (all nine joints) and say why."""
    if motion.recorder is not None:
        now = float(motion.data.time)
        for stage, qs in b.plans.items():
            pts = motion.tcp_points(qs) if stage != "base" else np.column_stack(
                [qs[:, :2], np.full(len(qs), 0.05)])  # fmt: skip
            motion.recorder.planned_path(now, stage, pts)
    res = motion.run(b.trajectory, np.arange(motion.robot.nq), stop=motion.guard())
    motion.base_drives += 1
    out.arm_time_s += b.arm_s
    out.joint_path_rad += b.arm_rad
    if res.stopped_by:
        motion.contact_stops += 1
        done = executed(b.trajectory, res.duration_s)
        motion.event(f"base: {res.stopped_by}; backing out along the driven path", "WARN")
        if len(done) > 1:
            lim = motion.robot.limits
            motion.run(time_parametrize(done[::-1], lim.velocity, lim.acceleration),
                       np.arange(motion.robot.nq))  # fmt: skip
        return f"base: stopped, {res.stopped_by}"
    motion.arm_history.clear()
    if b.unfold is not None:
        motion.arm_history.append(b.unfold.positions)
    return ""
