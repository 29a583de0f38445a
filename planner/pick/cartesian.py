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


def cartesian_line(
    solver: IKSolver,
    q_start: np.ndarray,
    p_end: np.ndarray,
    axis: np.ndarray,
    *,
    spacing: float = POINT_SPACING_M,
) -> tuple[np.ndarray | None, str]:
    """Joint waypoints (K, nq) moving the TCP from where it is at `q_start` to `p_end` along a
    straight line with the approach axis held at `axis`. Returns (None, reason) on failure."""
    robot = solver.robot
    p_start = robot.tcp_pose(q_start).translation
    n = max(1, int(np.ceil(np.linalg.norm(p_end - p_start) / spacing)))
    qs = [np.asarray(q_start, dtype=float)]
    for k in range(1, n + 1):
        point = p_start + (p_end - p_start) * (k / n)
        res = solver.solve(IKTarget(point, axis=axis), qs[-1], mode="arm", n_seeds=1)
        if not res.ok:
            return None, f"IK failed on the line at {k}/{n} (residual {res.residual:.2g})"
        if np.max(np.abs(res.q - qs[-1])) > MAX_JOINT_STEP:
            return None, f"joint jump of {np.max(np.abs(res.q - qs[-1])):.2f} rad on the line"
        qs.append(res.q)
    return np.asarray(qs), ""
