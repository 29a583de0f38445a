"""`Robot`: everything other packages need to know about the mobile manipulator."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np
import pinocchio as pin

from picksim.robots.limits import BASE_JOINTS, JointLimits
from picksim.robots.pinocchio_model import TCP_FRAME, acceleration_limits, build_pinocchio_model
from picksim.robots.srdf import disabled_collision_pairs
from picksim.robots.ur5_source import UR5_JOINTS, ur5_srdf

HOME_ARM_Q = np.array([0.0, -2.2, 2.3, -1.67, -1.5708, 0.0])
"""The folded arm pose the robot starts and drives in: tool over the base, inside its footprint."""


MOUNT_PAIRS: tuple[tuple[str, str], ...] = (
    ("mobile_base", "shoulder_link"),
    ("wrist_2_link", "tool"),
)
"""Pairs adjacent through a fixed joint, which inherit the adjacency: the shoulder turns on the
UR5 base bolted to the pedestal (MuJoCo's parent filter skips the pair already: welded bodies
count as one), and the tool is bolted to wrist 3, which turns on wrist 2 (the SRDF disables
wrist_2/wrist_3; the tool sits on the far side of the flange)."""


@dataclass(frozen=True)
class Robot:
    """Kinematics, limits and collision description of the base + UR5 + suction tool."""

    model: pin.Model
    geom_model: pin.GeometryModel
    limits: JointLimits
    disabled_pairs: tuple[tuple[str, str], ...]
    tcp_frame_id: int

    @property
    def joint_names(self) -> tuple[str, ...]:
        return self.limits.names

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def arm_slice(self) -> slice:
        return slice(len(BASE_JOINTS), self.model.nq)

    @property
    def base_slice(self) -> slice:
        return slice(0, len(BASE_JOINTS))

    def configuration(self, x: float, y: float, yaw: float, arm: np.ndarray | None = None):
        """Full joint vector from a base pose and an arm configuration (home by default)."""
        arm_q = HOME_ARM_Q if arm is None else np.asarray(arm, dtype=float)
        return np.concatenate([[x, y, yaw], arm_q])

    def tcp_pose(self, q: np.ndarray, data: pin.Data | None = None) -> pin.SE3:
        """World pose of the TCP (suction cup face; z axis = approach direction)."""
        data = data or self.model.createData()
        pin.framesForwardKinematics(self.model, data, np.asarray(q, dtype=float))
        return data.oMf[self.tcp_frame_id].copy()

    def frame_id(self, name: str) -> int:
        return self.model.getFrameId(name)


@cache
def load_robot() -> Robot:
    """Build (once per process) the robot from example-robot-data's UR5 and picksim's parts."""
    model, geom_model = build_pinocchio_model()
    names = tuple(model.names[1:])
    limits = JointLimits(
        names=names,
        lower=model.lowerPositionLimit.copy(),
        upper=model.upperPositionLimit.copy(),
        velocity=model.velocityLimit.copy(),
        acceleration=acceleration_limits(),
        effort=model.effortLimit.copy(),
    )
    assert names[: len(BASE_JOINTS)] == BASE_JOINTS and names[len(BASE_JOINTS) :] == UR5_JOINTS
    return Robot(
        model=model,
        geom_model=geom_model,
        limits=limits,
        disabled_pairs=tuple(disabled_collision_pairs(ur5_srdf())) + MOUNT_PAIRS,
        tcp_frame_id=model.getFrameId(TCP_FRAME),
    )
