"""`Robot`: everything other packages need to know about the mobile manipulator."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache, cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from picksim.robots.arm_description import (
    DEFAULT_ROBOT,
    ArmDescription,
    builtin_arm,
    resolve_arm,
)
from picksim.robots.hull_excess import hull_excess
from picksim.robots.limits import BASE_JOINTS, JointLimits
from picksim.robots.pinocchio_model import (
    BASE_FRAME,
    TCP_FRAME,
    TOOL_FRAME,
    acceleration_limits,
    build_pinocchio_model,
)
from picksim.robots.sphere_model import SphereModel, load_sphere_model
from picksim.robots.srdf import disabled_collision_pairs

TURN_LIMIT_MARGIN_RAD = 0.25
"""`Robot.arm_turned_toward` takes no equivalent this close to a joint limit: a goal there is
one the servo overshoots past the limit. Orchard 10030: home's pan taken a turn round, at 2 pi
(the limit), was reached at 6.2832 rad, and the arm planner refused that start as outside the
limits (two fruit failed at their pre-grasp). So home's pan and wrist 3 (0 rad) never turn."""

HOME_ARM_Q = np.array(builtin_arm(DEFAULT_ROBOT).home_q)
"""The UR5's folded home pose (every robot has its own: `Robot.home_arm_q`)."""


@dataclass(frozen=True)
class Robot:
    """Kinematics, limits and collision description of the base + arm + suction tool."""

    model: pin.Model
    geom_model: pin.GeometryModel
    limits: JointLimits
    disabled_pairs: tuple[tuple[str, str], ...]
    tcp_frame_id: int
    arm: ArmDescription
    home_arm_q: np.ndarray
    """The folded arm pose the robot starts and drives in: tool over the base."""
    reach_arm_q: np.ndarray
    """An open-elbow pose reaching ahead of the base: the stance IK's first seed."""

    @property
    def name(self) -> str:
        return self.arm.name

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

    @cached_property
    def spheres(self) -> SphereModel:
        """The planning sphere model of this robot (shipped, cached, or fitted on first use)."""
        return load_sphere_model(self.arm)

    @cached_property
    def hull_excess(self) -> dict[str, float]:
        """Link -> how far its convex hull (what MuJoCo collides) reaches past its spheres."""
        return hull_excess(self.arm, self.spheres)

    def configuration(self, x: float, y: float, yaw: float, arm: np.ndarray | None = None):
        """Full joint vector from a base pose and an arm configuration (home by default)."""
        arm_q = self.home_arm_q if arm is None else np.asarray(arm, dtype=float)
        return np.concatenate([[x, y, yaw], arm_q])

    @cached_property
    def turnable(self) -> np.ndarray:
        """Which arm joints span more than a whole turn, so that a turn (2 pi) round stays in
        range: on the UR arms all but the +-pi elbow (its limits rounded up past pi)."""
        lo, hi = self.limits.lower[self.arm_slice], self.limits.upper[self.arm_slice]
        return hi - lo > 2 * np.pi + 1e-6

    def arm_turned_toward(
        self, arm_q: np.ndarray, reference: np.ndarray | None = None, min_gain: float = 0.0
    ) -> np.ndarray:
        """Arm joints `arm_q` with whole turns (2 pi) added to each joint whose range spans
        more than a turn, to the equivalent nearest `reference` (arm joints; home by default),
        where that brings the joint more than `min_gain` (rad) nearer and stays inside its
        limits by TURN_LIMIT_MARGIN_RAD.

        Every link is placed exactly as at `arm_q` (a revolute joint's 2 pi equivalents are one
        placement), so every collision verdict is the same; only the joint travel to get there
        differs. IK converges to whichever equivalent its descent meets: a wrist at 4.26 rad
        where home has -1.57 is a 5.8 rad turn away, and the same placement at -2.02 is 0.45.
        Shelf 12600: the arm had no path from home to the first (two planners, 60 s of OMPL),
        and one in 0.1 s to the second."""
        arm_q = np.asarray(arm_q, dtype=float)
        ref = self.home_arm_q if reference is None else np.asarray(reference, dtype=float)
        lo, hi = self.limits.lower[self.arm_slice], self.limits.upper[self.arm_slice]
        moved = arm_q + 2 * np.pi * np.round((ref - arm_q) / (2 * np.pi))
        gain = np.abs(arm_q - ref) - np.abs(moved - ref)
        inside = (moved >= lo + TURN_LIMIT_MARGIN_RAD) & (moved <= hi - TURN_LIMIT_MARGIN_RAD)
        return np.where(self.turnable & inside & (gain > min_gain), moved, arm_q)

    def arm_turns(self, arm_q: np.ndarray) -> np.ndarray:
        """(G, 6): `arm_q` with one turnable joint a whole turn round (+-2 pi), each inside
        its limits by TURN_LIMIT_MARGIN_RAD: the same placement, reached from the other side
        of that joint's range. The UR's tool meets its forearm partway round wrist 2, which
        cuts that joint's range in two: trellis 24300 at sway 0.03 (UR3), tomato_0_7's
        pre-grasp had wrist 2 at -4.25 rad (nearest home's -1.57) with no arm path from home
        (de-astar and RRT-Connect, 100000 each, with no obstacles at all), and one in 0.0 s
        to the same placement at 2.03."""
        arm_q = np.asarray(arm_q, dtype=float)
        lo, hi = self.limits.lower[self.arm_slice], self.limits.upper[self.arm_slice]
        out = []
        for j in np.flatnonzero(self.turnable):
            for turn in (2 * np.pi, -2 * np.pi):
                moved = arm_q.copy()
                moved[j] += turn
                if lo[j] + TURN_LIMIT_MARGIN_RAD <= moved[j] <= hi[j] - TURN_LIMIT_MARGIN_RAD:
                    out.append(moved)
        return np.array(out).reshape(-1, len(arm_q))

    def tcp_pose(self, q: np.ndarray, data: pin.Data | None = None) -> pin.SE3:
        """World pose of the TCP (suction cup face; z axis = approach direction)."""
        data = data or self.model.createData()
        pin.framesForwardKinematics(self.model, data, np.asarray(q, dtype=float))
        return data.oMf[self.tcp_frame_id].copy()

    def frame_id(self, name: str) -> int:
        return self.model.getFrameId(name)


def mount_pairs(model: pin.Model) -> tuple[tuple[str, str], ...]:
    """Pairs adjacent through a fixed joint, which inherit the adjacency: the first arm link
    turns on the arm base bolted to the pedestal (MuJoCo's parent filter skips the pair already:
    welded bodies count as one), and the tool is bolted to the last link, which turns on the
    one before (e.g. the UR SRDF disables wrist_2/wrist_3; the tool sits past the flange)."""
    first, last = len(BASE_JOINTS) + 1, model.njoints - 1

    def body(joint: int) -> str:
        return next(f.name for f in model.frames if f.type == pin.BODY and f.parentJoint == joint)

    return ((BASE_FRAME, body(first)), (body(last - 1), TOOL_FRAME))


@cache
def _load(arm_key: str) -> Robot:
    arm = resolve_arm(arm_key)
    model, geom_model = build_pinocchio_model(arm)
    names = tuple(model.names[1:])
    limits = JointLimits(
        names=names,
        lower=model.lowerPositionLimit.copy(),
        upper=model.upperPositionLimit.copy(),
        velocity=model.velocityLimit.copy(),
        acceleration=acceleration_limits(arm),
        effort=model.effortLimit.copy(),
    )
    assert names[: len(BASE_JOINTS)] == BASE_JOINTS
    srdf_pairs = tuple(disabled_collision_pairs(arm.srdf)) if arm.srdf else ()
    home, reach = np.array(arm.home_q), np.array(arm.reach_q)
    home.setflags(write=False)
    reach.setflags(write=False)
    return Robot(
        model=model,
        geom_model=geom_model,
        limits=limits,
        disabled_pairs=srdf_pairs + mount_pairs(model),
        tcp_frame_id=model.getFrameId(TCP_FRAME),
        arm=arm,
        home_arm_q=home,
        reach_arm_q=reach,
    )


def load_robot(robot: str | Path = DEFAULT_ROBOT) -> Robot:
    """Build (once per process and robot) a built-in robot (`ur3`, `ur5`, `ur10`) or one from
    a robot file, on picksim's base with its suction tool. Raises RobotFileError /
    ArmModelError (ValueErrors, one line) for a bad name or file."""
    text = str(robot)
    key = text if not text.endswith(".json") else str(Path(text).resolve())
    return _load(key)
