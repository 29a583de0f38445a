"""The mobile manipulator as ONE Pinocchio model: planar base (x, y, yaw) + 6-DoF arm + suction cup.

This model is the single description of the robot's kinematics, inertia and collision geometry:
the MuJoCo builder (`robots.mujoco_builder`) walks it to create bodies, joints and geoms, so the
two simulators agree by construction (tested to 1e-9 on the TCP pose).
"""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin

from picksim.robots import parts
from picksim.robots.arm_description import UR_ACCELERATION, ArmDescription
from picksim.robots.limits import (
    BASE_ACCELERATION,
    BASE_EFFORT,
    BASE_JOINTS,
    BASE_POSITION_RANGE_M,
    BASE_VELOCITY,
)

BASE_FRAME = "mobile_base"
TOOL_FRAME = "tool"
TCP_FRAME = "tcp"
SLIDE_BODY_MASS_KG = 1.0
"""Mass of the two intermediate slide bodies (MuJoCo needs mass on every moving body)."""


def _box_inertia(mass: float, half: tuple[float, ...]) -> np.ndarray:
    x, y, z = (2 * h for h in half)
    return mass / 12.0 * np.diag([y * y + z * z, x * x + z * z, x * x + y * y])


def _coal_shape(geom: parts.PartGeom) -> coal.CollisionGeometry:
    if geom.shape == "box":
        return coal.Box(*(2 * h for h in geom.size))
    if geom.shape == "cylinder":
        return coal.Cylinder(geom.size[0], 2 * geom.size[1])
    if geom.shape == "sphere":
        return coal.Sphere(geom.size[0])
    raise ValueError(f"unsupported part shape {geom.shape!r}")


def _add_part_geoms(
    geom_model: pin.GeometryModel,
    model: pin.Model,
    frame_id: int,
    geoms: tuple[parts.PartGeom, ...],
) -> None:
    frame = model.frames[frame_id]
    for g in geoms:
        placement = frame.placement * pin.SE3(np.eye(3), np.array(g.pos))
        obj = pin.GeometryObject(g.name, frame.parentJoint, frame_id, placement, _coal_shape(g))
        obj.meshColor = np.array(g.rgba)
        geom_model.addGeometryObject(obj)


def _base_model() -> tuple[pin.Model, pin.GeometryModel, int]:
    """The three planar joints and the chassis, with the bin; returns the mobile_base frame id."""
    model = pin.Model()
    model.name = "picksim_mobile_manipulator"
    geom_model = pin.GeometryModel()
    slide_inertia = pin.Inertia(SLIDE_BODY_MASS_KG, np.zeros(3), 1e-3 * np.eye(3))
    parent, prev_frame = 0, 0
    joint_models = (pin.JointModelPX(), pin.JointModelPY(), pin.JointModelRZ())
    for name, jm, vel, eff in zip(BASE_JOINTS, joint_models, BASE_VELOCITY, BASE_EFFORT):
        lim = 2 * np.pi if name == "base_yaw" else BASE_POSITION_RANGE_M
        parent = model.addJoint(
            parent,
            jm,
            pin.SE3.Identity(),
            name,
            np.array([eff]),
            np.array([vel]),
            np.array([-lim]),
            np.array([lim]),
        )
        joint_frame = model.addJointFrame(parent, prev_frame)
        prev_frame = joint_frame
        if name != "base_yaw":
            model.appendBodyToJoint(parent, slide_inertia, pin.SE3.Identity())
            prev_frame = model.addBodyFrame(f"{name}_link", parent, pin.SE3.Identity(), joint_frame)
    chassis = parts.BASE_GEOMS[0]
    base_inertia = pin.Inertia(
        parts.BASE_MASS_KG, np.array(chassis.pos), _box_inertia(parts.BASE_MASS_KG, chassis.size)
    )
    model.appendBodyToJoint(parent, base_inertia, pin.SE3.Identity())
    base_frame = model.addBodyFrame(BASE_FRAME, parent, pin.SE3.Identity(), prev_frame)
    _add_part_geoms(geom_model, model, base_frame, parts.BASE_GEOMS + parts.bin_geoms())
    return model, geom_model, base_frame


def _arm_model(arm: ArmDescription) -> tuple[pin.Model, pin.GeometryModel]:
    """The arm's URDF, with its limit overrides; the geometries the tool replaces removed."""
    urdf = str(arm.urdf)
    model = pin.buildModelFromUrdf(urdf)
    dirs = [str(d) for d in arm.package_dirs]
    geom_model = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=dirs)
    if (
        model.nq != 6
        or model.nv != 6
        or any(model.joints[j].nq != 1 for j in range(1, model.njoints))
    ):
        raise ArmModelError(
            f"{arm.name}: the URDF must have 6 one-DoF joints, has {model.names[1:]}"
        )
    if not model.existFrame(arm.flange):
        raise ArmModelError(
            f"{arm.name}: the URDF has no frame {arm.flange!r} to mount the tool on"
        )
    limits = {k: np.array(v, dtype=float) for k, v in arm.limits.items()}
    if "lower" in limits:
        model.lowerPositionLimit = limits["lower"]
    if "upper" in limits:
        model.upperPositionLimit = limits["upper"]
    for key, name in (("velocity", "VelocityLimit"), ("effort", "EffortLimit")):
        if key in limits:  # symmetric: Pinocchio 4 keeps a lower and an upper bound
            setattr(model, f"upper{name}", limits[key])
            setattr(model, f"lower{name}", -limits[key])
    # e.g. the UR ee_link carries a 1 cm placeholder box; the suction tool replaces it.
    for obj in list(geom_model.geometryObjects):
        if obj.name.startswith(arm.drop_geoms):
            geom_model.removeGeometryObject(obj.name)
    return model, geom_model


class ArmModelError(ValueError):
    """An arm description whose URDF picksim cannot mount (one line)."""


def _add_tool(model: pin.Model, geom_model: pin.GeometryModel, flange: str) -> None:
    tool0 = model.frames[model.getFrameId(flange)]
    joint = tool0.parentJoint
    tool_frame = model.addBodyFrame(TOOL_FRAME, joint, tool0.placement, model.getFrameId(flange))
    length = 2 * parts.TOOL_GEOMS[0].size[1]
    radius = parts.TOOL_GEOMS[0].size[0]
    inertia_local = (
        parts.TOOL_MASS_KG
        / 12.0
        * np.diag([3 * radius**2 + length**2, 3 * radius**2 + length**2, 6 * radius**2])
    )
    tool_inertia = pin.Inertia(parts.TOOL_MASS_KG, np.array([0, 0, length / 2]), inertia_local)
    model.appendBodyToJoint(joint, tool_inertia, tool0.placement)
    tcp = tool0.placement * pin.SE3(np.eye(3), np.array([0.0, 0.0, parts.TCP_OFFSET_M]))
    model.addFrame(pin.Frame(TCP_FRAME, joint, tool_frame, tcp, pin.FrameType.OP_FRAME))
    _add_part_geoms(geom_model, model, tool_frame, parts.TOOL_GEOMS)


def build_pinocchio_model(arm: ArmDescription) -> tuple[pin.Model, pin.GeometryModel]:
    """The whole robot: joints base_x, base_y, base_yaw, then the arm's six joints."""
    base, base_geom, base_frame = _base_model()
    arm_model, arm_geom = _arm_model(arm)
    mount = pin.SE3(pin.rpy.rpyToMatrix(*arm.mount_rpy), np.array(arm.mount_xyz))
    model, geom_model = pin.appendModel(base, arm_model, base_geom, arm_geom, base_frame, mount)
    _add_tool(model, geom_model, arm.flange)
    model.name = "picksim_mobile_manipulator"
    return model, geom_model


def acceleration_limits(arm: ArmDescription) -> np.ndarray:
    """Acceleration limits in model joint order (URDFs have none: the arm description's, else
    the UR figures)."""
    return np.array(BASE_ACCELERATION + arm.limits.get("acceleration", UR_ACCELERATION), float)
