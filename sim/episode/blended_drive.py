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
check fails, the unfold is done after the drive (and then the fold before it): the old
sequence.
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

CHECK_STEP = min(EDGE_RESOLUTION, DEFAULT_EDGE_RESOLUTION_RAD)
"""The combined motion is checked at the finer of the base planner's step (m, rad) and the arm
planner's (rad): every joint, base or arm, moves at most this much between checked samples."""


@dataclass(frozen=True)
class Blend:
    """A drive with the arm motions that go with it: `fold` (from the arm's start to home,
    or None) and `unfold` (home to the goal's pre-grasp, or None), their arm paths' lengths."""

    trajectory: Trajectory
    fold: Trajectory | None
    unfold: Trajectory | None
    arm_rad: float
    plans: dict[str, np.ndarray]
    """The planned paths as full configurations, by stage ("base", "home", "pregrasp"):
    what the recording shows."""


def _arm_at(fold: Trajectory | None, unfold: Trajectory | None, home: np.ndarray, t: np.ndarray,
            total: float) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Arm positions and velocities at times t: the fold from 0, home, the unfold to `total`."""
    q = np.tile(home, (len(t), 1))
    qd = np.zeros_like(q)
    if fold is not None:
        for k in np.flatnonzero(t < fold.duration):
            q[k], qd[k] = fold.at(float(t[k]))
    if unfold is not None:
        begin = total - unfold.duration
        for k in np.flatnonzero(t > begin):
            q[k], qd[k] = unfold.at(float(t[k] - begin))
    return q, qd


def blend(motion: GuardedMotion, q: np.ndarray, base_goal: np.ndarray,
          pregrasp: np.ndarray | None) -> Blend | None:  # fmt: skip
    """The drive from q to `base_goal` with the fold (when the arm is not home) and, when
    `pregrasp` (arm joints) is given, the unfold to it; None when a path cannot be planned or
    the combined motion fails the whole-body check."""
    robot, planner = motion.robot, motion.planner
    arm, base = robot.arm_slice, robot.base_slice
    home = np.asarray(planner.home, dtype=float)
    others = motion.others()
    folded = np.asarray(q, dtype=float).copy()
    folded[arm] = home
    plan = planner.base_path(folded, base_goal, others)  # the plan the stance search made
    if not plan.solved or len(plan.waypoints) < 2:
        return None
    whole = planner.whole_body_checker(others, None)
    lim = robot.limits
    path = np.tile(folded, (len(plan.waypoints), 1))
    path[:, base] = plan.waypoints
    free_arm = np.full(robot.nq - 3, 1e3)  # the arm stays folded on the drive's own path
    drive = time_parametrize(path, np.r_[lim.velocity[base], free_arm],
                             np.r_[lim.acceleration[base], free_arm], checker=whole)  # fmt: skip
    arm_rad, fold, unfold = 0.0, None, None
    plans = {"base": path}
    if np.max(np.abs(q[arm] - home)) > 1e-9:
        fold_plan = planner.arm_path(q, home, others, None)
        if not fold_plan.solved:
            return None
        checker = planner.arm_checker(q, others, None)
        fold = motion.arm_traj(fold_plan.waypoints, FREE_SPEED_SCALE, checker)
        arm_rad += path_length(fold_plan.waypoints)
        plans["home"] = np.tile(q, (len(fold_plan.waypoints), 1))
        plans["home"][:, arm] = fold_plan.waypoints
    if pregrasp is not None:
        at_goal = folded.copy()
        at_goal[base] = base_goal
        unfold_plan = planner.arm_path(at_goal, pregrasp, others, None)
        if not unfold_plan.solved:
            return None
        checker = planner.arm_checker(at_goal, others, None)
        unfold = motion.arm_traj(unfold_plan.waypoints, FREE_SPEED_SCALE, checker)
        arm_rad += path_length(unfold_plan.waypoints)
        plans["pregrasp"] = np.tile(at_goal, (len(unfold_plan.waypoints), 1))
        plans["pregrasp"][:, arm] = unfold_plan.waypoints
    arm_s = (fold.duration if fold else 0.0) + (unfold.duration if unfold else 0.0)
    total = max(drive.duration, arm_s)
    n = max(2, int(np.ceil(total / 0.01)) + 1)
    t = np.linspace(0.0, total, n)
    pos = np.empty((n, robot.nq))
    vel = np.empty((n, robot.nq))
    for k, tk in enumerate(t):
        pos[k], vel[k] = drive.at(float(tk))
    pos[:, arm], vel[:, arm] = _arm_at(fold, unfold, home, t, total)
    if not np.all(whole.edges_valid(pos[:-1], pos[1:], CHECK_STEP)):
        return None
    return Blend(Trajectory(t, pos, vel, "blended"), fold, unfold, arm_rad, plans)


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
    out.arm_time_s += (b.fold.duration if b.fold else 0.0) + (b.unfold.duration if b.unfold
                                                               else 0.0)  # fmt: skip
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
