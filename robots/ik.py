"""Inverse kinematics of the TCP with Pinocchio: damped least squares, several seeds.

Targets fix the TCP position and either the whole orientation or only the approach axis (the
TCP z axis): a suction cup is symmetric about its axis, so the roll about it is left free, which
makes far more fruit reachable. Modes: `arm` (base locked at the seed's base pose) and
`whole-body` (base x, y, yaw move too). Joint limits are respected by clamping every iterate.

The step is Levenberg-Marquardt style: dq = J^T (J J^T + lambda I)^-1 e with
lambda = DAMPING * |e|^2 + MIN_DAMPING, which behaves like Gauss-Newton near a solution
(fast convergence) and like gradient descent far from it or near singularities.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from picksim.robots.robot import Robot

DAMPING = 1e-2
MIN_DAMPING = 1e-9
MAX_STEP_RAD = 0.4
STALL_RATIO = 1e-3
STALL_ITERS = 12
"""A descent whose error has not dropped by STALL_RATIO in STALL_ITERS iterations has stalled."""
SEED_RANGE_RAD = np.pi
"""Random seeds draw arm joints from +-this range (inside the URDF's wider limits)."""


class IKStatus(enum.Enum):
    SOLVED = "solved"
    NOT_CONVERGED = "not_converged"
    BAD_INPUT = "bad_input"


@dataclass(frozen=True)
class IKTarget:
    """A TCP target in the world frame. `rotation` fixes the whole orientation; otherwise
    `axis` (unit, the direction the cup points) fixes only the approach axis."""

    position: np.ndarray
    axis: np.ndarray | None = None
    rotation: np.ndarray | None = None


@dataclass(frozen=True)
class IKResult:
    q: np.ndarray
    status: IKStatus
    residual: float
    position_error: float
    angle_error: float
    iterations: int
    seeds_tried: int
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.status is IKStatus.SOLVED


def _validate(robot: Robot, target: IKTarget, q_seed: np.ndarray) -> str:
    if q_seed.shape != (robot.nq,) or not np.all(np.isfinite(q_seed)):
        return f"seed must be {robot.nq} finite joint values"
    p = np.asarray(target.position, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        return "target position must be 3 finite numbers"
    if target.rotation is not None:
        r = np.asarray(target.rotation, dtype=float)
        if r.shape != (3, 3) or not np.allclose(r.T @ r, np.eye(3), atol=1e-6):
            return "target rotation must be a 3x3 rotation matrix"
    elif target.axis is not None:
        a = np.asarray(target.axis, dtype=float)
        if a.shape != (3,) or not np.all(np.isfinite(a)) or np.linalg.norm(a) < 1e-9:
            return "target axis must be a non-zero 3-vector"
    return ""


@dataclass(frozen=True)
class _Goal:
    """A target as float arrays, normalised once per solve (not once per iteration)."""

    position: np.ndarray
    axis: tuple[float, float, float] | None
    rotation: np.ndarray | None

    @staticmethod
    def of(target: IKTarget) -> _Goal:
        rotation = None if target.rotation is None else np.asarray(target.rotation, dtype=float)
        axis = None
        if rotation is None and target.axis is not None:
            a = np.asarray(target.axis, dtype=float)
            a = a / np.linalg.norm(a)
            axis = (float(a[0]), float(a[1]), float(a[2]))
        return _Goal(np.asarray(target.position, dtype=float), axis, rotation)


class IKSolver:
    """Reusable solver (holds Pinocchio data) for one robot."""

    def __init__(self, robot: Robot, max_iters: int = 150, tol: float = 1e-6) -> None:
        self.robot = robot
        self.data = robot.model.createData()
        self.max_iters = max_iters
        self.tol = tol

    def _error(self, q: np.ndarray, target: IKTarget) -> tuple[np.ndarray, np.ndarray, float]:
        """Task error e, task Jacobian J (world-aligned at the TCP) and angle error."""
        return self._task(q, _Goal.of(target))

    def residual(self, target: IKTarget, q: np.ndarray) -> float:
        """What `solve` accepts a solution by, at q: the norm of the task error (position in
        m and angle in rad, stacked)."""
        e, _, _ = self._task(np.asarray(q, dtype=float), _Goal.of(target))
        return math.sqrt(float(e @ e))

    def _task(self, q: np.ndarray, goal: _Goal) -> tuple[np.ndarray, np.ndarray, float]:
        model, data, fid = self.robot.model, self.data, self.robot.tcp_frame_id
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        pose = data.oMf[fid]
        jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        rot = pose.rotation
        e_pos = goal.position - pose.translation
        if goal.rotation is not None:
            e_rot = rot @ pin.log3(rot.T @ goal.rotation)
            angle = math.sqrt(float(e_rot @ e_rot))
            return np.concatenate([e_pos, e_rot]), jac, angle
        if goal.axis is None:
            return e_pos, jac[:3], 0.0
        d = goal.axis
        a0, a1, a2 = float(rot[0, 2]), float(rot[1, 2]), float(rot[2, 2])
        c0, c1, c2 = a1 * d[2] - a2 * d[1], a2 * d[0] - a0 * d[2], a0 * d[1] - a1 * d[0]
        n = math.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        dot = a0 * d[0] + a1 * d[1] + a2 * d[2]
        angle = math.atan2(n, dot)
        if n > 1e-12:
            k = angle / n
            e_rot = (c0 * k, c1 * k, c2 * k)
        elif dot < 0:  # opposite: rotate about any axis orthogonal to a_cur
            e_rot = tuple(rot[:, 0] * np.pi)
        else:
            e_rot = (0.0, 0.0, 0.0)
        # Rotation about the current axis does not change the approach: project it out.
        a = rot[:, 2]
        ang = jac[3:]
        task = np.empty((6, jac.shape[1]))
        task[:3] = jac[:3]
        task[3:] = ang - np.outer(a, a @ ang)
        return np.array([*e_pos, *e_rot]), task, angle

    def _descend(self, q: np.ndarray, target: IKTarget | _Goal, active: np.ndarray):
        """Damped least squares from q. Stops at convergence, after max_iters, or once the
        error has not improved by STALL_RATIO for STALL_ITERS iterations (a local minimum:
        going on would not converge, and failed solves dominate the stance search's cost)."""
        goal = target if isinstance(target, _Goal) else _Goal.of(target)
        lo, hi = self.robot.limits.lower, self.robot.limits.upper
        eye = None
        best, stalled = math.inf, 0
        for it in range(1, self.max_iters + 1):
            e, jac, angle = self._task(q, goal)
            err = math.sqrt(float(e @ e))
            if err < self.tol:
                return q, err, angle, it
            if err < best * (1.0 - STALL_RATIO):
                best, stalled = err, 0
            else:
                stalled += 1
                if stalled >= STALL_ITERS:
                    return q, err, angle, it
            ja = jac[:, active]
            if eye is None:
                eye = np.eye(ja.shape[0])
            lam = DAMPING * err * err + MIN_DAMPING
            dq = ja.T @ np.linalg.solve(ja @ ja.T + lam * eye, e)
            step = float(np.max(np.abs(dq)))
            if step > MAX_STEP_RAD:
                dq *= MAX_STEP_RAD / step
            q = q.copy()
            q[active] += dq
            np.clip(q, lo, hi, out=q)
        e, _, angle = self._task(q, goal)
        return q, math.sqrt(float(e @ e)), angle, self.max_iters

    def solve(
        self,
        target: IKTarget,
        q_seed: np.ndarray,
        *,
        mode: str = "arm",
        rng: np.random.Generator | None = None,
        n_seeds: int = 8,
        tolerance: float = 1e-4,
        descent: Callable[[np.ndarray, _Goal, np.ndarray], np.ndarray | None] | None = None,
    ) -> IKResult:
        """Solve from `q_seed`, then from up to `n_seeds - 1` random arm seeds drawn with `rng`.

        Returns the first solution within `tolerance` (residual = norm of position error in m and
        angle error in rad), else the best attempt with status NOT_CONVERGED. `descent(q0, goal,
        active)`, if given, descends in this solver's stead where it can (e.g. the same steps
        compiled, `planner.pick.batch_ik.compiled_descent`) and returns where it ended, or None
        to leave that seed to this solver; either way this solver judges the result by its own
        residual."""
        q_seed = np.asarray(q_seed, dtype=float)
        problem = _validate(self.robot, target, q_seed)
        if mode not in ("arm", "whole-body"):
            problem = f"unknown IK mode {mode!r} (arm or whole-body)"
        if problem:
            return IKResult(q_seed, IKStatus.BAD_INPUT, np.inf, np.inf, np.inf, 0, 0, problem)
        active = np.arange(self.robot.nq)
        if mode == "arm":
            active = active[self.robot.arm_slice]
        rng = rng if rng is not None else np.random.default_rng(0)
        goal = _Goal.of(target)
        best: tuple[np.ndarray, float, float, int] | None = None
        total_iters = 0
        for k in range(n_seeds):
            q0 = np.clip(q_seed, self.robot.limits.lower, self.robot.limits.upper)
            if k > 0:
                q0 = q0.copy()
                arm = self.robot.arm_slice
                q0[arm] = rng.uniform(-SEED_RANGE_RAD, SEED_RANGE_RAD, size=q0[arm].shape)
            q = descent(q0, goal, active) if descent is not None else None
            if q is None:
                q, err, angle, iters = self._descend(q0, goal, active)
            else:
                e, _, angle = self._task(q, goal)
                err, iters = math.sqrt(float(e @ e)), 0
            total_iters += iters
            if best is None or err < best[1]:
                best = (q, err, angle, iters)
            if err <= tolerance:
                break
        q, err, angle, _ = best
        pos_err = float(
            np.linalg.norm(self.robot.tcp_pose(q, self.data).translation - target.position)
        )
        status = IKStatus.SOLVED if err <= tolerance else IKStatus.NOT_CONVERGED
        reason = "" if status is IKStatus.SOLVED else f"best residual {err:.3g} after {k + 1} seeds"
        return IKResult(q, status, err, pos_err, angle, total_iters, k + 1, reason)
