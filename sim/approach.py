"""Cartesian motions near the fruit, executed by tracking a moving TCP target.

Every control tick a few damped-least-squares IK iterations, warm-started from the last command,
turn the current TCP target into joint targets, commanded with their finite-difference velocity.
- `approach`: the cup closes in on the fruit along the approach axis; the target is the fruit's
  CURRENT contact point pulled back by what is left of the stand-off (shrinking smoothly to
  zero), so a swaying fruit is followed. Whenever the fruit drifts more than TRACK_TOLERANCE_M
  from where the approach was last aimed, the aim is updated and counted as a replan.
- `pull`: with the fruit held, the TCP backs away along the axis until the stem gives way.
- `retreat`: the same backing away, over a set distance, with the fruit free of its stem.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from robots.ik import IKSolver, IKTarget
from sim.executor import Executor

TRACK_TOLERANCE_M = 0.01
CONTROL_PERIOD_S = 0.01
APPROACH_SPEED_MPS = 0.08
PULL_SPEED_MPS = 0.05
RETREAT_SPEED_MPS = 0.1
SETTLE_S = 0.2
CONTACT_TOLERANCE_M = 0.012
"""The cup may seal when the TCP is this close to the contact point."""


@dataclass
class TrackResult:
    reached: bool
    replans: int
    miss_m: float
    duration_s: float
    stopped_by: str = ""


def _smoothstep(x: float) -> float:
    x = min(max(x, 0.0), 1.0)
    return x * x * (3.0 - 2.0 * x)


def _track(
    ex: Executor,
    ik: IKSolver,
    target: Callable[[float], np.ndarray],
    axis: np.ndarray,
    duration_s: float,
    stop: Callable[[], str] | None = None,
) -> tuple[float, str]:
    """Follow target(progress in [0, 1]) for duration_s (+ settle); returns (time, stopped_by)."""
    world, data = ex.world, ex.data
    arm = np.arange(world.robot.nq)[world.robot.arm_slice]
    steps = max(1, int(round(CONTROL_PERIOD_S / world.model.opt.timestep)))
    q_cmd = ex.q()
    t0 = data.time
    n_ticks = int(np.ceil((duration_s + SETTLE_S) / CONTROL_PERIOD_S))
    for tick in range(1, n_ticks + 1):
        progress = _smoothstep(tick * CONTROL_PERIOD_S / duration_s)
        res = ik.solve(IKTarget(target(progress), axis=axis), q_cmd, mode="arm", n_seeds=1)
        q_new = res.q if res.residual < 1e-2 else q_cmd
        qd = (q_new - q_cmd) / CONTROL_PERIOD_S
        q_cmd = q_new
        for _ in range(steps):
            q_des, qd_des = ex.target.copy(), np.zeros(world.robot.nq)
            q_des[arm], qd_des[arm] = q_cmd[arm], qd[arm]
            ex.command(q_des, qd_des)
            ex.step()
        reason = stop() if stop is not None else ""
        if reason:
            ex.command(ex.q(), np.zeros(world.robot.nq))
            return float(data.time - t0), reason
    return float(data.time - t0), ""


def approach(
    ex: Executor,
    ik: IKSolver,
    fruit_body: int,
    fruit_radius: float,
    axis: np.ndarray,
    standoff_m: float,
    depth_m: float,
    on_replan: Callable[[float], None] | None = None,
) -> TrackResult:
    """Drive the TCP from the stand-off to contact with the (possibly moving) fruit."""
    data = ex.data
    aim = data.xpos[fruit_body].copy()
    replans = 0

    def target(progress: float) -> np.ndarray:
        nonlocal aim, replans
        centre = data.xpos[fruit_body].copy()
        drift = float(np.linalg.norm(centre - aim))
        if drift > TRACK_TOLERANCE_M:
            aim = centre
            replans += 1
            if on_replan is not None:
                on_replan(drift)
        left = (1.0 - progress) * standoff_m
        return centre - axis * (fruit_radius - depth_m + left)

    duration, _ = _track(ex, ik, target, axis, standoff_m / APPROACH_SPEED_MPS)
    contact = data.xpos[fruit_body] - axis * (fruit_radius - depth_m)
    miss = float(np.linalg.norm(data.site_xpos[ex.world.tcp_site] - contact))
    return TrackResult(miss <= CONTACT_TOLERANCE_M, replans, miss, duration)


def pull(
    ex: Executor, ik: IKSolver, axis: np.ndarray, distance_m: float, stop: Callable[[], str]
) -> TrackResult:
    """Back the TCP away along -axis by up to distance_m; `stop()` ends it (stem gave way)."""
    start = ex.data.site_xpos[ex.world.tcp_site].copy()
    duration, why = _track(
        ex, ik, lambda s: start - axis * (distance_m * s), axis, distance_m / PULL_SPEED_MPS, stop
    )
    moved = float(np.linalg.norm(ex.data.site_xpos[ex.world.tcp_site] - start))
    return TrackResult(bool(why), 0, moved, duration, why)


def retreat(ex: Executor, ik: IKSolver, axis: np.ndarray, distance_m: float) -> TrackResult:
    """Back the TCP away along -axis by distance_m (the fruit has come off its stem)."""
    start = ex.data.site_xpos[ex.world.tcp_site].copy()
    duration, _ = _track(
        ex, ik, lambda s: start - axis * (distance_m * s), axis, distance_m / RETREAT_SPEED_MPS
    )
    moved = float(np.linalg.norm(ex.data.site_xpos[ex.world.tcp_site] - start))
    return TrackResult(True, 0, moved, duration)
