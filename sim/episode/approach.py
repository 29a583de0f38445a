"""Motions near the fruit (approach, pull, retreat) executed along CHECKED joint paths.

Every path here is a joint path that the planning model checked at the dense edge resolution
before the arm moved along it: a straight TCP line solved by IK point by point
(`planner.pick.cartesian.cartesian_line`), or a stretch of motion the arm has just executed
(free a moment ago). The servos are commanded along the piecewise-linear joint path itself
(the exact segments that were checked), with a smooth progress profile and the path's velocity
as feed-forward, so what MuJoCo executes is what was checked, up to the servos' tracking error.

A swaying fruit is followed by re-aiming: when the fruit has drifted more than
TRACK_TOLERANCE_M from where the current line ends, a new line from the commanded pose to the
fruit's current contact point is solved and checked before the arm switches to it (`retarget`);
a line that does not pass stops the motion.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from picksim.sim.episode.executor import Executor

TRACK_TOLERANCE_M = 0.01
CONTROL_PERIOD_S = 0.01
APPROACH_SPEED_MPS = 0.08
"""Mean TCP speed over the last APPROACH_SLOW_M of an approach (the cup stops 2 mm short of the
fruit: `stance.CONTACT_DEPTH_M`), where a swaying fruit is re-aimed at most precisely."""
APPROACH_FAST_SPEED_MPS = 0.25
"""Mean TCP speed over the rest of the approach, from the pre-grasp (STANDOFF_M out)."""
APPROACH_SLOW_M = 0.03
PULL_SPEED_MPS = 0.05
"""Twice this (0.1) saves 0.3 s a pick but the arm then springs off its path when the stem
gives way (orchard seed 7113, apple_1_2_1: 56 mrad tracking error on the retreat)."""
RETREAT_SPEED_MPS = 0.1
RETARGET_RAD_PER_S = 0.5
"""A new path taken by re-aiming is followed over the time left of the motion, but at least
over its joint length at this mean speed (the peak is 1.5x): one switched to near the end of a
motion was run in 40 ms and left the tracking tube (orchard seed 10703 at sway 0.04,
apple_1_1_1: 0.051 rad)."""
SETTLE_S = 0.2
"""The longest a path-following motion holds its end pose for the servos to catch up
(`Executor.settled`)."""
CONTACT_TOLERANCE_M = 0.012
"""The cup may seal when the TCP is this close to the contact point."""

Retarget = Callable[[np.ndarray], "np.ndarray | str | None"]
"""Given the commanded joints now: None (keep the path), a new checked path starting there, or
a reason (str) to stop."""


@dataclass
class LineResult:
    """How a path-following motion ended; `executed` holds the commanded joint samples (one per
    control period, the start included), so the motion can be retraced."""

    completed: bool
    duration_s: float
    progress: float
    """Fraction of the (last) path's length reached."""
    executed: np.ndarray
    stopped_by: str = ""
    replans: int = 0


def _smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


class _Arc:
    """A piecewise-linear joint path parametrised by the fraction of its max-norm length."""

    def __init__(self, path: np.ndarray) -> None:
        self.path = np.asarray(path, dtype=float)
        seg = np.abs(np.diff(self.path, axis=0)).max(axis=1) if len(self.path) > 1 else []
        self.cum = np.concatenate([[0.0], np.cumsum(seg)])
        self.length = float(self.cum[-1])

    def at(self, s: float) -> np.ndarray:
        if self.length <= 0:
            return self.path[-1].copy()
        d = min(max(s, 0.0), 1.0) * self.length
        k = int(np.clip(np.searchsorted(self.cum, d, side="right") - 1, 0, len(self.path) - 2))
        span = self.cum[k + 1] - self.cum[k]
        w = 0.0 if span <= 0 else (d - self.cum[k]) / span
        return (1 - w) * self.path[k] + w * self.path[k + 1]

    def at_many(self, s: np.ndarray) -> np.ndarray:
        """`at` for every fraction of `s` (N,) at once: (N, nq), the same numbers."""
        if self.length <= 0:
            return np.repeat(self.path[-1:], len(s), axis=0)
        d = np.clip(s, 0.0, 1.0) * self.length
        k = np.clip(np.searchsorted(self.cum, d, side="right") - 1, 0, len(self.path) - 2)
        span = self.cum[k + 1] - self.cum[k]
        w = np.where(span > 0, (d - self.cum[k]) / np.where(span > 0, span, 1.0), 0.0)[:, None]
        return (1 - w) * self.path[k] + w * self.path[k + 1]


def _smoothsteps(x: np.ndarray) -> np.ndarray:
    """`_smoothstep` of every element."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _commands(arc: _Arc, s0: float, s1: float, dur: float, dt: float,
              n: int) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The commanded configurations of steps k = 1..n of a motion along `arc` from fraction
    s0 to s1 in `dur`, and of the instant one step later (the velocity feed-forward): what
    `follow_path` computes step by step, all at once (the same numbers)."""
    t = np.arange(1, n + 1) * dt
    return _at_times(arc, s0, s1, dur, t), _at_times(arc, s0, s1, dur, t + dt)


def _at_times(arc: _Arc, s0: float, s1: float, dur: float, t: np.ndarray) -> np.ndarray:
    """The configurations `t` seconds into a smoothstep motion along `arc` from fraction s0 to
    s1 in `dur`."""
    return arc.at_many(s0 + (s1 - s0) * _smoothsteps(t / dur))


def path_samples(path: np.ndarray, start: float, end: float, n: int) -> np.ndarray:
    """(n, nq) configurations of `path` from fraction `start` to `end` of its length, as
    `follow_path` runs it (the fraction of the max-norm length)."""
    return _Arc(path).at_many(np.linspace(start, end, n))


def motion_samples(path: np.ndarray, start: float, end: float, duration_s: float,
                   later_s: np.ndarray) -> np.ndarray:  # fmt: skip
    """(len(later_s), nq) configurations that `follow_path` commands `later_s` seconds into a
    motion along `path` from fraction `start` to `end` in `duration_s`."""
    later = np.asarray(later_s, dtype=float)
    return _at_times(_Arc(path), start, end, max(duration_s, 1e-9), later)


def follow_path(
    ex: Executor,
    path: np.ndarray,
    duration_s: float,
    *,
    start: float = 0.0,
    end: float = 1.0,
    stop: Callable[[], str] | None = None,
    retarget: Retarget | None = None,
    settle_s: float = SETTLE_S,
) -> LineResult:
    """Command the arm joints along `path` ((K, nq) robot joint waypoints; only the arm's
    columns are used, the base is held) from fraction `start` to `end` of its length in
    `duration_s`, smoothly from rest to rest. `stop()` is asked every physics step (a non-empty
    reason holds the arm where it is and ends the motion); `retarget(q_cmd)` every control
    period (see `Retarget`); a new path is followed from its start over the time left (at
    least RETARGET_RAD_PER_S's worth)."""
    world, data = ex.world, ex.data
    arm = np.arange(world.robot.nq)[world.robot.arm_slice]
    dt = world.model.opt.timestep
    per_tick = max(1, int(round(CONTROL_PERIOD_S / dt)))
    arc = _Arc(path)
    t0 = float(data.time)
    executed = [arc.at(start)[arm]]
    replans, s0, s1, dur = 0, start, end, max(duration_s, dt)
    t_local, k = 0.0, 0
    q_cmd = arc.at(s0)
    n_move = int(np.ceil(dur / dt))
    n_total = n_move + int(round(settle_s / dt))
    cmds, aheads = _commands(arc, s0, s1, dur, dt, n_total)
    while k < n_total:
        k += 1
        t_local = k * dt
        q_cmd, q_next = cmds[k - 1], aheads[k - 1]
        q_des, qd_des = ex.target.copy(), np.zeros(world.robot.nq)
        q_des[arm] = q_cmd[arm]
        if k < n_move:
            qd_des[arm] = (q_next[arm] - q_cmd[arm]) / dt
        ex.command(q_des, qd_des)
        ex.step()
        if k >= n_move and ex.settled(arm):
            break
        if k % per_tick == 0:
            executed.append(q_cmd[arm].copy())
        why = stop() if stop is not None else ""
        if why:
            ex.command(ex.q(), np.zeros(world.robot.nq))
            executed.append(q_cmd[arm].copy())
            done = s0 + (s1 - s0) * _smoothstep(t_local / dur)
            return LineResult(False, float(data.time) - t0, done, np.array(executed), why, replans)
        if retarget is not None and k % per_tick == 0 and k < n_move:
            new = retarget(q_cmd)
            if isinstance(new, str):
                ex.command(ex.q(), np.zeros(world.robot.nq))
                executed.append(q_cmd[arm].copy())
                done = s0 + (s1 - s0) * _smoothstep(t_local / dur)
                return LineResult(
                    False, float(data.time) - t0, done, np.array(executed), new, replans
                )
            if new is not None:
                replans += 1
                arc = _Arc(new)
                left = max(dur - t_local, 4 * CONTROL_PERIOD_S, arc.length / RETARGET_RAD_PER_S)
                dur, s0, s1, k = left, 0.0, 1.0, 0
                n_move = int(np.ceil(dur / dt))
                n_total = n_move + int(round(settle_s / dt))
                cmds, aheads = _commands(arc, s0, s1, dur, dt, n_total)
    executed.append(q_cmd[arm].copy())
    return LineResult(True, float(data.time) - t0, s1, np.array(executed), "", replans)


def line_duration(distance_m: float, speed_mps: float) -> float:
    """Time for a rest-to-rest smoothstep over `distance_m` whose peak speed is 1.5x the mean:
    the mean speed is `speed_mps`."""
    return max(distance_m / speed_mps, 4 * CONTROL_PERIOD_S)


def contact_point(ex: Executor, fruit_body: int, axis: np.ndarray, offset_m: float) -> np.ndarray:
    """Where the cup meets the fruit as MuJoCo has it now (centre - axis * offset)."""
    return ex.data.xpos[fruit_body] - axis * offset_m


def contact_miss(ex: Executor, fruit_body: int, axis: np.ndarray, offset_m: float) -> float:
    """Distance from the TCP to the fruit's current contact point (`contact_point`)."""
    contact = contact_point(ex, fruit_body, axis, offset_m)
    return float(np.linalg.norm(ex.data.site_xpos[ex.world.tcp_site] - contact))
