"""Write the robot into an `MjSpec` by walking its Pinocchio model (the one description).

Each moving Pinocchio joint becomes a MuJoCo body carrying the joint and the joint's whole
inertia; fixed frames that carry geometry (the UR5 `base_link`, the suction `tool`) become fixed
child bodies, massless, so that MuJoCo contact filtering works per link exactly as the SRDF means.
"""

from __future__ import annotations

import coal
import mujoco
import numpy as np
import pinocchio as pin

from picksim.robots.pinocchio_model import TCP_FRAME
from picksim.robots.robot import Robot

_SLIDE_AXES = {"PX": (1, 0, 0), "PY": (0, 1, 0), "PZ": (0, 0, 1)}
_HINGE_AXES = {"RX": (1, 0, 0), "RY": (0, 1, 0), "RZ": (0, 0, 1)}

ARM_RGBA = (0.55, 0.6, 0.68, 1.0)
ARMATURE = 0.05
"""Reflected rotor inertia of each joint (kg m^2 or kg): it steadies the position servos."""
JOINT_DAMPING = 1.0


def _quat_wxyz(rotation: np.ndarray) -> list[float]:
    q = pin.Quaternion(rotation)
    return [q.w, q.x, q.y, q.z]


def _set_pose(element, placement: pin.SE3) -> None:
    element.pos = placement.translation.tolist()
    element.quat = _quat_wxyz(placement.rotation)


SERVO_MAX_RAD_S = 112.0
"""The stiffest an arm servo may be relative to its joint's inertia (sqrt(kp / I) at the home
pose, armature included): the UR5's stiffest joint, wrist_3, is 111.8 rad/s. Sized from the
effort limit alone, the UR3 of example-robot-data (which carries the UR10's efforts) came out at
140-225 rad/s: a servo that saturates its effort at those gains loses the implicit damping and
chatters (+-effort every step, "tracking error" stops in 8 of 30 picks)."""


SERVO_DAMPING_STEPS = 0.9
"""An arm servo's damping is at most this x its joint's inertia / the spec's physics step
(else SERVO_DAMPING_PER_KP x its stiffness). MuJoCo integrates an actuator's damping
implicitly only while its force is inside the effort limit; clamped, the damping acts
explicitly, and a jolt that saturates the servos (the cup striking a fruit, a re-aimed
approach) can start a cycle of +-effort every step that keeps itself saturated. Orchard seed
13402, UR3, sway 0.04: its pan and wrist 2 chattered at +-2 rad/s for the rest of the episode,
the arm never got home and 12 fruit were not attempted; a cap of 1.8 (each joint below
2 I / dt, its own inertia at home) fixed that one. But joints that move together have less
inertia than each alone: orchard seed 17404, sway 0.03, UR5 (order two-opt), the shoulder lift,
elbow and wrist 1 chattered at +-150, +-150 and +-28 N m after a re-aim, 0.05 rad off a still
command, and the tracking guard stopped the approach (15/16). dt x the top eigenvalue of
M(q)^-1 Kv there was 7.8, and 3.1 at home. Kicked along that mode at 60 configurations the arm
holds (tests/sim/test_servo_saturation.py), the gains of 1.8 and 0.1 kp never settled in 4
(UR3), 41 (UR5) and 7 (UR10) of 180 kicks each; at 0.7x them in 7 (UR5) and 1 (UR10); at
half of them (0.9 and 0.05 kp) in none. 17404 then picks 16/16, and
orchard 10000:10010 (exact) 160/160 as before, 0 contacts, 983.3 s of episodes (was 989.2)."""
SERVO_DAMPING_PER_KP = 0.05
"""An arm servo's damping where SERVO_DAMPING_STEPS does not cap it: x its stiffness (s)."""


def _joint_inertias(robot: Robot) -> np.ndarray:
    """Diagonal of the joint-space inertia at the home pose, armature included."""
    q = robot.configuration(0.0, 0.0, 0.0)
    return np.diag(pin.crba(robot.model, robot.model.createData(), q)) + ARMATURE


def _servo_gains(robot: Robot, joint_index: int, inertia: float,
                 step_s: float) -> tuple[float, float]:  # fmt: skip
    """Position-servo stiffness and damping, sized from the joint's effort limit, an arm servo
    capped at SERVO_MAX_RAD_S for its inertia and its damping at SERVO_DAMPING_STEPS for the
    physics step `step_s`."""
    effort = robot.limits.effort[joint_index]
    name = robot.joint_names[joint_index]
    if name.startswith("base"):
        kp = 40.0 * effort
        return kp, 0.15 * kp
    kp = min(30.0 * effort, inertia * SERVO_MAX_RAD_S**2)
    return kp, min(SERVO_DAMPING_PER_KP * kp, SERVO_DAMPING_STEPS * inertia / step_s)


def _body_frames(model: pin.Model, geom_model: pin.GeometryModel) -> dict[int, int]:
    """Pinocchio frame id -> MuJoCo body order: the main body of each joint, plus fixed frames
    that carry geometry or the TCP."""
    frames: dict[int, int] = {}
    for j in range(1, model.njoints):
        joint_frame = model.getFrameId(model.names[j], pin.FrameType.JOINT)
        main = next(
            i
            for i, f in enumerate(model.frames)
            if f.type == pin.FrameType.BODY and f.parentFrame == joint_frame
        )
        frames[main] = j
    carriers = {o.parentFrame for o in geom_model.geometryObjects}
    carriers.add(model.frames[model.getFrameId(TCP_FRAME)].parentFrame)
    for fid in sorted(carriers - frames.keys()):
        frames[fid] = model.frames[fid].parentJoint
    return frames


def _ancestor_body(model: pin.Model, frame_id: int, bodies: dict[int, object]) -> int:
    fid = model.frames[frame_id].parentFrame
    while fid not in bodies and fid != 0:
        fid = model.frames[fid].parentFrame
    return fid


def _add_geom(spec: mujoco.MjSpec, body, obj: pin.GeometryObject, local: pin.SE3) -> None:
    geom = body.add_geom(name=obj.name)
    _set_pose(geom, local)
    shape = obj.geometry
    if isinstance(shape, coal.Box):
        geom.type = mujoco.mjtGeom.mjGEOM_BOX
        geom.size = list(shape.halfSide)
    elif isinstance(shape, coal.Cylinder):
        geom.type = mujoco.mjtGeom.mjGEOM_CYLINDER
        geom.size = [shape.radius, shape.halfLength, 0.0]
    elif isinstance(shape, coal.Sphere):
        geom.type = mujoco.mjtGeom.mjGEOM_SPHERE
        geom.size = [shape.radius, 0.0, 0.0]
    else:
        mesh_name = f"mesh_{obj.name}"
        if spec.mesh(mesh_name) is None:
            spec.add_mesh(name=mesh_name, file=obj.meshPath, scale=list(obj.meshScale))
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = mesh_name
    is_mesh = geom.type == mujoco.mjtGeom.mjGEOM_MESH
    geom.rgba = list(ARM_RGBA) if is_mesh else np.asarray(obj.meshColor, dtype=float).tolist()


def add_robot_to_spec(spec: mujoco.MjSpec, robot: Robot) -> None:
    """Add bodies, joints, geoms, the TCP site, position actuators and SRDF contact exclusions.
    Set the spec's timestep first: the servos' damping is sized for it (`SERVO_DAMPING_STEPS`)."""
    model, geom_model = robot.model, robot.geom_model
    frames = _body_frames(model, geom_model)
    inertias = _joint_inertias(robot)
    bodies: dict[int, object] = {}
    world_frames: dict[int, pin.SE3] = {}  # placement of each body frame in its joint frame
    for fid in sorted(frames):
        frame = model.frames[fid]
        parent_fid = _ancestor_body(model, fid, bodies)
        parent = bodies.get(parent_fid, spec.worldbody)
        parent_in_joint = world_frames.get(parent_fid, pin.SE3.Identity())
        j = frames[fid]
        is_joint_body = model.frames[frame.parentFrame].type == pin.FrameType.JOINT
        if is_joint_body:
            local = parent_in_joint.inverse() * model.jointPlacements[j]
            in_joint = pin.SE3.Identity()
        else:
            local = parent_in_joint.inverse() * frame.placement
            in_joint = frame.placement
        body = parent.add_body(name=frame.name)
        _set_pose(body, local)
        body.explicitinertial = True
        arm = not model.names[j].startswith("base")
        body.gravcomp = 1.0 if arm else 0.0
        if is_joint_body:
            _add_joint(spec, body, robot, j, inertias)
            inertia = model.inertias[j]
            body.mass = inertia.mass
            body.ipos = inertia.lever.tolist()
            i = inertia.inertia
            body.fullinertia = [i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]
        else:
            body.mass = 0.0
        bodies[fid] = body
        world_frames[fid] = in_joint
    for obj in geom_model.geometryObjects:
        fid = (
            obj.parentFrame
            if obj.parentFrame in bodies
            else _ancestor_body(model, obj.parentFrame, bodies)
        )
        _add_geom(spec, bodies[fid], obj, world_frames[fid].inverse() * obj.placement)
    tcp = model.frames[model.getFrameId(TCP_FRAME)]
    site = bodies[tcp.parentFrame].add_site(name=TCP_FRAME)
    _set_pose(site, world_frames[tcp.parentFrame].inverse() * tcp.placement)
    site.size = [0.01, 0.0, 0.0]
    for a, b in robot.disabled_pairs:
        spec.add_exclude(bodyname1=a, bodyname2=b)


def _add_joint(spec: mujoco.MjSpec, body, robot: Robot, j: int, inertias: np.ndarray) -> None:
    model = robot.model
    short = model.joints[j].shortname().removeprefix("JointModel")
    name = model.names[j]
    idx = robot.joint_names.index(name)
    joint = body.add_joint(name=name)
    if short in _SLIDE_AXES:
        joint.type = mujoco.mjtJoint.mjJNT_SLIDE
        joint.axis = list(_SLIDE_AXES[short])
    elif short in _HINGE_AXES:
        joint.type = mujoco.mjtJoint.mjJNT_HINGE
        joint.axis = list(_HINGE_AXES[short])
    else:
        raise ValueError(f"joint {name}: unsupported Pinocchio joint type {short}")
    lo, hi = float(robot.limits.lower[idx]), float(robot.limits.upper[idx])
    # The spec's compiler may read angles in degrees (MJCF's default); ranges are given in its unit.
    unit = (
        180.0 / np.pi if spec.compiler.degree and joint.type == mujoco.mjtJoint.mjJNT_HINGE else 1
    )
    joint.range = [lo * unit, hi * unit]
    joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    joint.armature = ARMATURE
    joint.damping = [JOINT_DAMPING, 0.0, 0.0]
    kp, kv = _servo_gains(robot, idx, float(inertias[idx]), float(spec.option.timestep))
    act = spec.add_actuator(name=name, target=name)
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    act.set_to_position(kp=kp, kv=kv)
    act.ctrlrange = [lo, hi]  # actuator ranges are never converted
    act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    effort = float(robot.limits.effort[idx])
    act.forcerange = [-effort, effort]
    act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
