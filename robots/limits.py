"""Joint limits of the mobile manipulator, in one place: position, velocity, acceleration, effort.

Arm position, velocity and effort limits come from the arm's URDF (example-robot-data's for the
UR arms), with the overrides of its description; acceleration limits from the description
(`arm_description.UR_ACCELERATION` for the UR arms: URDFs have none). Base limits are those of
an omnidirectional platform of the kind sold with a UR5 on it (Clearpath's Ridgeback: its
controller's limits, `BASE_VELOCITY`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

BASE_JOINTS: tuple[str, ...] = ("base_x", "base_y", "base_yaw")

BASE_POSITION_RANGE_M = 100.0
"""The base slides are limited to +-this many metres; the scene's floor bounds are tighter."""
BASE_VELOCITY = (1.0, 1.0, 4.0)  # m/s, m/s, rad/s
BASE_ACCELERATION = (1.0, 1.0, 25.0)  # m/s^2, m/s^2, rad/s^2
"""The Clearpath Ridgeback's mecanum drive controller (ridgeback_control config/control.yaml:
linear x and y 1.0 m/s and 1.0 m/s^2, angular z 4.0 rad/s and 25 rad/s^2). Until issue 13 the
base had made-up "slow, safe" limits of half the speed and acceleration and a quarter of the
turn rate; at these, orchard seed 0's yaw servo peaks at 0.53 of its effort, the whole robot's
tracking error at 12.7 mrad."""
BASE_EFFORT = (800.0, 800.0, 300.0)  # N, N, N m


@dataclass(frozen=True)
class JointLimits:
    """Per-joint limits, aligned with `names` (the Pinocchio and MuJoCo joint order)."""

    names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray
    effort: np.ndarray

    def within(self, q: np.ndarray, tol: float = 1e-9) -> bool:
        """True when every joint of `q` is finite and inside its position limits."""
        q = np.asarray(q, dtype=float)
        return bool(
            np.all(np.isfinite(q))
            and np.all(q >= self.lower - tol)
            and np.all(q <= self.upper + tol)
        )

    def violations(self, q: np.ndarray) -> list[str]:
        """Human-readable list of the joints of `q` that are non-finite or out of limits."""
        out = []
        for name, v, lo, hi in zip(self.names, np.asarray(q, float), self.lower, self.upper):
            if not np.isfinite(v):
                out.append(f"{name} is {v}")
            elif v < lo or v > hi:
                out.append(f"{name}={v:.4g} outside [{lo:.4g}, {hi:.4g}]")
        return out

    def clip(self, q: np.ndarray) -> np.ndarray:
        return np.clip(q, self.lower, self.upper)
