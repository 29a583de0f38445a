"""Whole-body IK and Cartesian approach lines for many seeds in one compiled call.

`robots.ik.IKSolver`'s damped least squares (same error, damping, step clamp, clipping and
stall rule), compiled with numba and run over a whole batch of seeds: ~50x cheaper per solve
than the Python solver, whose per-iteration overhead would dominate the reachability oracle.
Solutions agree with IKSolver's to 1e-12 (tests/planner/test_reach_oracle.py); the oracle hands
every solution it keeps to IKSolver as the seed, so the acceptance test stays IKSolver's.

May import planner and robots; never mujoco or rerun.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from picksim.planner.collision.sphere_kinematics import PRISMATIC, chain_from_model, joint_poses
from picksim.planner.pick.cartesian import MAX_JOINT_STEP, POINT_SPACING_M
from picksim.robots import ik as ik_module
from picksim.robots.ik import IKResult, IKSolver, IKTarget
from picksim.robots.robot import Robot


@nb.njit(cache=True)
def _cholesky_solve(a, b, n):
    """Solve a x = b for a symmetric positive definite (n, n) a; a is overwritten."""
    for j in range(n):
        d = a[j, j]
        for k in range(j):
            d -= a[j, k] * a[j, k]
        d = np.sqrt(max(d, 1e-300))
        a[j, j] = d
        for i in range(j + 1, n):
            v = a[i, j]
            for k in range(j):
                v -= a[i, k] * a[j, k]
            a[i, j] = v / d
    x = b.copy()
    for i in range(n):
        for k in range(i):
            x[i] -= a[i, k] * x[k]
        x[i] /= a[i, i]
    for i in range(n - 1, -1, -1):
        for k in range(i + 1, n):
            x[i] -= a[k, i] * x[k]
        x[i] /= a[i, i]
    return x


@nb.njit(cache=True)
def _tcp_error(q, target, axis, chain, tcp, active, rot, pos, e, jac):
    """IKSolver._error for an axis target: fills e (6,) and the task Jacobian jac (6, nq);
    returns |e|."""
    parents, rotations, translations, axes, kinds, q_index, q_fixed = chain
    tcp_joint, tcp_rot, tcp_pos, moves = tcp
    joint_poses(q, parents, rotations, translations, axes, kinds, q_index, q_fixed, rot, pos)
    p = np.zeros(3)
    a_cur = np.zeros(3)
    x_cur = np.zeros(3)
    for a in range(3):
        p[a] = pos[tcp_joint, a]
        for b in range(3):
            p[a] += rot[tcp_joint, a, b] * tcp_pos[b]
            a_cur[a] += rot[tcp_joint, a, b] * tcp_rot[b, 2]
            x_cur[a] += rot[tcp_joint, a, b] * tcp_rot[b, 0]
    norm = np.sqrt(axis[0] ** 2 + axis[1] ** 2 + axis[2] ** 2)
    ad = axis / norm
    cx = a_cur[1] * ad[2] - a_cur[2] * ad[1]
    cy = a_cur[2] * ad[0] - a_cur[0] * ad[2]
    cz = a_cur[0] * ad[1] - a_cur[1] * ad[0]
    n = np.sqrt(cx * cx + cy * cy + cz * cz)
    dot = a_cur[0] * ad[0] + a_cur[1] * ad[1] + a_cur[2] * ad[2]
    angle = np.arctan2(n, dot)
    for a in range(3):
        e[a] = target[a] - p[a]
    if n > 1e-12:
        e[3], e[4], e[5] = cx / n * angle, cy / n * angle, cz / n * angle
    elif dot < 0:
        e[3], e[4], e[5] = x_cur[0] * np.pi, x_cur[1] * np.pi, x_cur[2] * np.pi
    else:
        e[3], e[4], e[5] = 0.0, 0.0, 0.0
    jac[:] = 0.0
    for j in range(1, len(parents)):
        col = q_index[j]
        if col < 0 or not moves[j] or not active[j]:
            continue
        w = np.zeros(3)
        for a in range(3):
            for b in range(3):
                w[a] += rot[j, a, b] * axes[j, b]
        if kinds[j] == PRISMATIC:
            for a in range(3):
                jac[a, col] = w[a]
            continue
        dx, dy, dz = p[0] - pos[j, 0], p[1] - pos[j, 1], p[2] - pos[j, 2]
        jac[0, col] = w[1] * dz - w[2] * dy
        jac[1, col] = w[2] * dx - w[0] * dz
        jac[2, col] = w[0] * dy - w[1] * dx
        # rotation rows projected off the current axis (turning about it changes nothing)
        wa = w[0] * a_cur[0] + w[1] * a_cur[1] + w[2] * a_cur[2]
        for a in range(3):
            jac[3 + a, col] = w[a] - a_cur[a] * wa
    err = 0.0
    for a in range(6):
        err += e[a] * e[a]
    return np.sqrt(err)


@nb.njit(cache=True)
def _descend(q, target, axis, chain, tcp, active, lower, upper, max_iters, tol, params, work):
    """IKSolver._descend from q (already inside the limits): (q, residual)."""
    damping, min_damping, max_step = params[0], params[1], params[2]
    stall_ratio, stall_iters = params[3], int(params[4])
    rot, pos, e, jac = work
    err = _tcp_error(q, target, axis, chain, tcp, active, rot, pos, e, jac)
    best, stalled = np.inf, 0
    for _ in range(max_iters):
        if err < tol:
            break
        if err < best * (1.0 - stall_ratio):
            best, stalled = err, 0
        else:
            stalled += 1
            if stalled >= stall_iters:
                break
        lam = damping * err * err + min_damping
        a = jac @ jac.T
        for k in range(6):
            a[k, k] += lam
        dq = jac.T @ _cholesky_solve(a, e.copy(), 6)
        step = np.max(np.abs(dq))
        if step > max_step:
            dq *= max_step / step
        q = np.minimum(np.maximum(q + dq, lower), upper)
        err = _tcp_error(q, target, axis, chain, tcp, active, rot, pos, e, jac)
    return q, err


@nb.njit(cache=True)
def _work(n_joints, nq):
    return np.empty((n_joints, 3, 3)), np.empty((n_joints, 3)), np.empty(6), np.empty((6, nq))


@nb.njit(cache=True)
def _batch_ik(targets, axes_in, seeds, chain, tcp, active, lower, upper, max_iters, tol, params):
    """DLS IK of every row (joints where `active`); returns (q (N, nq), residual (N,))."""
    work = _work(len(chain[0]), seeds.shape[1])
    out, res = np.empty_like(seeds), np.empty(len(seeds))
    for n in range(len(seeds)):
        q0 = np.minimum(np.maximum(seeds[n], lower), upper)
        args = (chain, tcp, active, lower, upper, max_iters, tol, params, work)
        out[n], res[n] = _descend(q0, targets[n], axes_in[n], *args)
    return out, res


@nb.njit(cache=True)
def _batch_lines(starts, ends, axes_in, chain, tcp, active, lower, upper, max_iters, tol, params,
                 accept, spacing, max_jump, max_points):  # fmt: skip
    """`cartesian_line` for every row (arm joints `active`): (status (N,): 0 made, else the
    point k where IK failed, or -k where the joint jump exceeded max_jump; waypoints
    (N, max_points + 1, nq); points (N,))."""
    nq = starts.shape[1]
    work = _work(len(chain[0]), nq)
    status = np.zeros(len(starts), np.int64)
    points = np.zeros(len(starts), np.int64)
    out = np.zeros((len(starts), max_points + 1, nq))
    zero = np.zeros(3)
    for r in range(len(starts)):
        q = starts[r].copy()
        rot, pos, e, jac = work
        _tcp_error(q, zero, axes_in[r], chain, tcp, active, rot, pos, e, jac)
        p0 = -e[:3]
        d = ends[r] - p0
        n = max(1, int(np.ceil(np.sqrt(d[0] ** 2 + d[1] ** 2 + d[2] ** 2) / spacing)))
        if n > max_points:
            status[r] = 1
            continue
        points[r] = n
        out[r, 0] = q
        for k in range(1, n + 1):
            point = p0 + d * (k / n)
            q0 = np.minimum(np.maximum(out[r, k - 1], lower), upper)
            args = (chain, tcp, active, lower, upper, max_iters, tol, params, work)
            q, err = _descend(q0, point, axes_in[r], *args)
            if not err <= accept:
                status[r] = k
                break
            if np.max(np.abs(q - out[r, k - 1])) > max_jump:
                status[r] = -k
                break
            out[r, k] = q
    return status, out, points


class BatchIK:
    """IKSolver's axis-target solves (whole-body or arm only) and `cartesian_line`, for many
    rows in one compiled call. `max_iters` and `tol` as IKSolver's."""

    def __init__(self, robot: Robot, max_iters: int = 150, tol: float = 1e-6) -> None:
        model = robot.model
        self.chain = chain_from_model(model)
        if not np.array_equal(
            self.chain.q_index[1:], [model.joints[j].idx_q for j in range(1, model.njoints)]
        ):
            raise ValueError("BatchIK needs one configuration column per joint, in model order")
        frame = model.frames[robot.tcp_frame_id]
        moves = np.zeros(model.njoints, dtype=np.bool_)
        j = frame.parentJoint
        while j > 0:
            moves[j] = True
            j = model.parents[j]
        self.tcp = (
            int(frame.parentJoint),
            np.array(frame.placement.rotation),
            np.array(frame.placement.translation),
            moves,
        )
        self.whole_body = np.ones(model.njoints, dtype=np.bool_)
        self.arm = np.array(
            [j > 0 and model.joints[j].idx_q >= robot.arm_slice.start for j in range(model.njoints)]
        )
        self.lower, self.upper = robot.limits.lower.copy(), robot.limits.upper.copy()
        self.max_iters, self.tol = int(max_iters), float(tol)
        self.params = np.array(
            [
                ik_module.DAMPING,
                ik_module.MIN_DAMPING,
                ik_module.MAX_STEP_RAD,
                ik_module.STALL_RATIO,
                ik_module.STALL_ITERS,
            ]
        )

    def _common(self, active: np.ndarray) -> tuple:
        return (
            self.chain.packed(),
            self.tcp,
            active,
            self.lower,
            self.upper,
            self.max_iters,
            self.tol,
            self.params,
        )

    def solve(
        self, targets: np.ndarray, axes: np.ndarray, seeds: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Whole-body: (q (N, nq), residual (N,)) from seeds (N, nq) for TCP targets (N, 3)
        with approach axes (N, 3)."""
        seeds = np.ascontiguousarray(seeds, dtype=float).reshape(len(seeds), -1)
        if len(seeds) == 0:
            return seeds.copy(), np.zeros(0)
        targets = np.ascontiguousarray(targets, dtype=float)
        axes = np.ascontiguousarray(axes, dtype=float)
        return _batch_ik(targets, axes, seeds, *self._common(self.whole_body))

    def lines(
        self,
        starts: np.ndarray,
        ends: np.ndarray,
        axes: np.ndarray,
        accept: float = 1e-4,
        spacing: float = POINT_SPACING_M,
        max_jump: float = MAX_JOINT_STEP,
        max_points: int = 64,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`cartesian_line(solver, start, end, axis)` per row, arm only: (status (N,): 0 when
        the line was made, k > 0 when IK failed at point k (or the line needs more than
        `max_points`: 1), -k for a joint jump at point k; waypoints (N, max_points + 1, nq),
        valid up to points (N,) + 1)."""
        starts = np.ascontiguousarray(starts, dtype=float).reshape(len(starts), -1)
        ends = np.ascontiguousarray(ends, dtype=float).reshape(-1, 3)
        axes = np.ascontiguousarray(axes, dtype=float).reshape(-1, 3)
        common = self._common(self.arm)
        return _batch_lines(starts, ends, axes, *common, accept, spacing, max_jump, max_points)


_BATCH: dict[tuple[int, int, float], tuple[Robot, BatchIK]] = {}


def batch_for(solver: IKSolver) -> BatchIK:
    """The BatchIK with `solver`'s robot, iteration cap and tolerance (built once)."""
    robot = solver.robot
    key = (id(robot), solver.max_iters, solver.tol)
    if key not in _BATCH or _BATCH[key][0] is not robot:
        _BATCH[key] = (robot, BatchIK(robot, solver.max_iters, solver.tol))
    return _BATCH[key][1]


def compiled_descent(solver: IKSolver):
    """A `descent` for `solver.solve`: its damped least squares (the same damping, step clamp,
    clipping and stall rule), compiled, for approach-axis targets; None (the solver descends
    itself) for any other. The solver still draws the seeds and judges every result by its
    own residual on Pinocchio's TCP pose. The descents agree with the solver's own to ~1e-12
    from most seeds; where one wanders (near a singularity or a joint limit) the two can end
    apart, and either verdict is a verdict on that seed. The stance search solves thousands
    of these an episode: the solver's per-iteration Python cost was most of its time."""
    batch = batch_for(solver)
    nq = solver.robot.nq

    def descend(q0: np.ndarray, goal, active: np.ndarray) -> np.ndarray | None:
        if goal.axis is None or goal.rotation is not None:
            return None
        mask = batch.whole_body if len(active) == nq else batch.arm
        q, _ = _batch_ik(goal.position[None], np.array([goal.axis]), q0[None],
                         *batch._common(mask))  # fmt: skip
        return q[0]

    return descend


def solve_axis(
    solver: IKSolver,
    target: IKTarget,
    q_seed: np.ndarray,
    *,
    mode: str,
    rng: np.random.Generator,
    n_seeds: int,
    tolerance: float = 1e-4,
) -> IKResult:
    """`solver.solve(target, q_seed, mode=, rng=, n_seeds=, tolerance=)` with each descent
    compiled (`compiled_descent`)."""
    return solver.solve(target, q_seed, mode=mode, rng=rng, n_seeds=n_seeds,
                        tolerance=tolerance, descent=compiled_descent(solver))  # fmt: skip
