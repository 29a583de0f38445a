"""Straight TCP lines in Cartesian space (approach, pull, retreat) as joint waypoints.

Each point on the line is solved by IK seeded with the previous solution (arm only, base held),
so the joint path stays continuous; a jump larger than MAX_JOINT_STEP between neighbours means
the line crosses a singularity or a branch of the IK, and the line is refused.
"""

from __future__ import annotations

import numpy as np

from picksim.robots.ik import IKSolver, IKTarget

MAX_JOINT_STEP = 0.25
"""Largest joint change (rad) allowed between neighbouring points of a Cartesian line."""
POINT_SPACING_M = 0.01
ACCEPT_RESIDUAL = 1e-4
"""A point is on the line when the solver's residual there is within this (IKSolver.solve's
default tolerance, the test the point-by-point solve applies)."""


def cartesian_line(
    solver: IKSolver,
    q_start: np.ndarray,
    p_end: np.ndarray,
    axis: np.ndarray,
    *,
    spacing: float = POINT_SPACING_M,
) -> tuple[np.ndarray | None, str]:
    """Joint waypoints (K, nq) moving the TCP from where it is at `q_start` to `p_end` along a
    straight line with the approach axis held at `axis`. Returns (None, reason) on failure.

    The points are solved by the compiled twin of the solver's descent (`BatchIK.lines`, the
    same steps, agreeing to ~1e-12) and accepted by the solver's own test at every point
    (Pinocchio's TCP pose within the solve tolerance of the point, joints inside their
    limits, no jump past MAX_JOINT_STEP); a line that does not pass is solved point by point
    by the solver itself, which then gives the verdict and the reason. The stance search
    asks for hundreds of lines an episode, and the solver's per-iteration Python cost was
    most of their time."""
    q_start = np.asarray(q_start, dtype=float)
    p_end, axis = np.asarray(p_end, dtype=float), np.asarray(axis, dtype=float)
    line = _compiled_line(solver, q_start, p_end, axis, spacing)
    if line is not None:
        return line, ""
    return _solved_line(solver, q_start, p_end, axis, spacing)


def _solved_line(solver, q_start, p_end, axis, spacing) -> tuple[np.ndarray | None, str]:
    robot = solver.robot
    p_start = robot.tcp_pose(q_start).translation
    n = max(1, int(np.ceil(np.linalg.norm(p_end - p_start) / spacing)))
    qs = [q_start]
    for k in range(1, n + 1):
        point = p_start + (p_end - p_start) * (k / n)
        res = solver.solve(IKTarget(point, axis=axis), qs[-1], mode="arm", n_seeds=1)
        if not res.ok:
            return None, f"IK failed on the line at {k}/{n} (residual {res.residual:.2g})"
        if np.max(np.abs(res.q - qs[-1])) > MAX_JOINT_STEP:
            return None, f"joint jump of {np.max(np.abs(res.q - qs[-1])):.2f} rad on the line"
        qs.append(res.q)
    return np.asarray(qs), ""


def _compiled_line(solver, q_start, p_end, axis, spacing) -> np.ndarray | None:
    """The line by `BatchIK.lines`, if it made one that passes the solver's acceptance test at
    every point (see `cartesian_line`); else None."""
    from picksim.planner.pick.batch_ik import batch_for  # it builds on this module's constants

    robot = solver.robot
    status, waypoints, points = batch_for(solver).lines(
        q_start[None], p_end[None], axis[None], ACCEPT_RESIDUAL, spacing, MAX_JOINT_STEP
    )
    if status[0] != 0 or not np.array_equal(waypoints[0, 0], q_start):
        return None
    qs = waypoints[0, : points[0] + 1]
    p_start = robot.tcp_pose(q_start).translation
    n = len(qs) - 1
    if n != max(1, int(np.ceil(np.linalg.norm(p_end - p_start) / spacing))):
        return None
    lim = robot.limits
    if np.any(qs < lim.lower) or np.any(qs > lim.upper):
        return None
    if np.any(np.abs(np.diff(qs, axis=0)) > MAX_JOINT_STEP):
        return None
    for k in range(1, n + 1):
        point = p_start + (p_end - p_start) * (k / n)
        if not solver.residual(IKTarget(point, axis=axis), qs[k]) <= ACCEPT_RESIDUAL:
            return None
    return qs.copy()
