"""Scene + robot compiled into one MuJoCo model, with the indices the simulation needs."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from picksim.robots.mujoco_builder import add_robot_to_spec
from picksim.robots.pinocchio_model import TOOL_FRAME as TOOL_BODY
from picksim.robots.robot import Robot
from picksim.scenes.model import Scene
from picksim.scenes.mujoco_bodies import add_scene_to_spec

TIMESTEP_S = 0.004
"""implicitfast is stable at 2-5 ms with the position servos (DESIGN.md)."""
SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
"""MuJoCo's sleeping: a tree at rest (below `opt.sleep_tolerance` for mjMINAWAKE steps) is not
simulated until something awake touches it or an equality ties it to an awake tree (the
suction weld). The fruit hanging still on their stems were most of a step's cost: 85 us a step
of the orchard at its start, 17 us with them asleep (seed 10003, this machine). The robot
(actuated) never sleeps; a fruit in its bin touches it and stays awake: the pile's contacts
are then most of a late step's cost (290 us a step over the last 30% of orchard 10041; 201
with the pile at condim 3, sliding friction only: not done, since the robot's motions changed
with it and, under sway, its outcomes: orchard 10508 at sway 0.02 lost a fruit to the
tracking tube). Swaying fruit are moved through their stems' anchors, which does not wake
them: a swaying episode turns sleeping off (`SwayDriver`)."""


@dataclass(frozen=True)
class World:
    """A compiled model and where the robot lives inside it."""

    model: mujoco.MjModel
    scene: Scene
    robot: Robot
    qpos_adr: np.ndarray
    """qpos address of each robot joint, in the robot's joint order."""
    dof_adr: np.ndarray
    actuator_ids: np.ndarray
    robot_body_ids: frozenset[int]
    tcp_site: int

    def start_configuration(self) -> np.ndarray:
        b = self.scene.base_start
        return self.robot.configuration(b.x, b.y, b.yaw)

    def new_data(self) -> mujoco.MjData:
        """Fresh data with the robot at its start pose, servos holding it, kinematics done."""
        data = mujoco.MjData(self.model)
        q0 = self.start_configuration()
        data.qpos[self.qpos_adr] = q0
        data.ctrl[self.actuator_ids] = q0
        mujoco.mj_forward(self.model, data)
        return data

    def robot_contacts(self, data: mujoco.MjData) -> list[tuple[str, str, float]]:
        """Contacts of a robot geom with anything outside the robot: (robot geom, other, dist)."""
        out = []
        for c in data.contact[: data.ncon]:
            b1 = self.model.geom_bodyid[c.geom1]
            b2 = self.model.geom_bodyid[c.geom2]
            r1, r2 = b1 in self.robot_body_ids, b2 in self.robot_body_ids
            if r1 != r2:
                mine, other = (c.geom1, c.geom2) if r1 else (c.geom2, c.geom1)
                out.append((self.model.geom(mine).name, _geom_label(self.model, other), c.dist))
        return out


def _geom_label(model: mujoco.MjModel, geom: int) -> str:
    name = model.geom(geom).name
    return name or model.body(model.geom_bodyid[geom]).name


def build_spec(scene: Scene, robot: Robot) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = f"picksim_{scene.name}"
    spec.compiler.degree = False
    spec.option.timestep = TIMESTEP_S
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.enableflags |= SLEEP
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 720
    add_scene_to_spec(spec, scene)
    add_robot_to_spec(spec, robot)
    for fruit in scene.fruit:
        # The suction cup: an inactive weld, tool (holder) first, switched on at contact.
        spec.add_equality(
            name=f"suction/{fruit.name}",
            type=mujoco.mjtEq.mjEQ_WELD,
            objtype=mujoco.mjtObj.mjOBJ_BODY,
            name1=TOOL_BODY,
            name2=f"fruit/{fruit.name}",
            active=False,
        )
    return spec


def build_world(scene: Scene, robot: Robot) -> World:
    """Compile scene and robot into one model."""
    model = build_spec(scene, robot).compile()
    joints = [model.joint(n) for n in robot.joint_names]
    first_robot_body = model.joint(robot.joint_names[0]).bodyid[0]
    robot_bodies = frozenset(
        b for b in range(model.nbody) if _has_ancestor(model, b, int(first_robot_body))
    )
    return World(
        model=model,
        scene=scene,
        robot=robot,
        qpos_adr=np.array([int(j.qposadr[0]) for j in joints]),
        dof_adr=np.array([int(j.dofadr[0]) for j in joints]),
        actuator_ids=np.array([model.actuator(n).id for n in robot.joint_names]),
        robot_body_ids=robot_bodies,
        tcp_site=model.site("tcp").id,
    )


def _has_ancestor(model: mujoco.MjModel, body: int, ancestor: int) -> bool:
    while body > 0:
        if body == ancestor:
            return True
        body = int(model.body_parentid[body])
    return False
