"""The robot's own body in the planning model, where spheres alone disagree with MuJoCo.

MuJoCo collides the links' convex hulls and the base's exact boxes; the planner checks spheres
fitted to the meshes. Each checker here closes one gap that a contact in an untuned sweep
showed (each with a test against MuJoCo as ground truth, tests/sim):
- the chassis, bin and pedestal as the boxes they are, placed at the base pose;
- the pedestal under the arm, which the links mounted on it always overlap (shelf seed 500: the
  upper arm ran into it);
- self pairs whose hulls reach past the spheres (the tool folded against the forearm: up to
  16 mm), with the near link's spheres grown by `self_pad`;
- the upper arm and forearm, whose hulls bulge up to 30 mm past their spheres, grown by
  `hull_pads` (18 mm on the UR5) against the world.

May import planner, robots and scenes; never mujoco or rerun.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

import numpy as np

from picksim.planner.collision.environment import environment_from_primitives
from picksim.planner.collision.sphere_checker import SphereChecker
from picksim.planner.collision.sphere_robot import sphere_robot_from_robot
from picksim.robots import parts
from picksim.robots.limits import BASE_JOINTS
from picksim.robots.robot import Robot, mount_pairs
from picksim.scenes.model import Primitive

CHASSIS_MARGIN_M = 0.01
HULL_SLACK_M = 0.0025
"""Added to what the obstacle margin leaves of a link's hull excess (`Robot.hull_excess`),
which is measured on samples of the hull."""
SELF_PAD_M = 0.02
"""Measured on the UR5: its hulls reach up to 16 mm past the spheres of the padded pairs in
20,000 random poses; an arm whose hulls bulge more than the UR5's (SELF_PAD_REFERENCE_M) gets
the difference on top."""
SELF_PAD_REFERENCE_M = 0.0302
"""The UR5's largest hull excess (forearm_link), which SELF_PAD_M was measured with."""
PADDED_PAIRS = (
    ("tool", "forearm_link"),
    ("tool", "upper_arm_link"),
    ("wrist_2_link", "upper_arm_link"),
)
"""(grown, as is) link pairs checked with the first link's spheres grown by the self pad (UR
link names; pairs an arm does not have are skipped)."""

Spheres = dict[str, tuple[np.ndarray, np.ndarray]]
"""Link name -> (centres (K, 3) in the link frame, radii (K,))."""


def hull_pads(robot: Robot, obstacle_margin: float) -> dict[str, float]:
    """Link -> how much its spheres grow against the world beyond `obstacle_margin`: what is
    left of its hull excess, plus HULL_SLACK_M, rounded up to the mm (the UR5: upper arm and
    forearm, 18 mm each); links the margin covers are absent."""
    out = {}
    for link, excess in robot.hull_excess.items():
        if excess > obstacle_margin:
            out[link] = float(np.ceil((excess - obstacle_margin + HULL_SLACK_M) * 1e3) / 1e3)
    return out


def self_pad(robot: Robot) -> float:
    """How much the near link of each padded self pair grows."""
    return SELF_PAD_M + max(0.0, max(robot.hull_excess.values()) - SELF_PAD_REFERENCE_M)


def mount_links(robot: Robot) -> tuple[str, ...]:
    """The arm's links that sit on the pedestal: those fixed to the base (the arm's own base,
    e.g. the UR `base_link`) and the first moving link (the UR `shoulder_link`)."""
    yaw_joint = len(BASE_JOINTS)
    on_base = [k for k in robot.hull_excess
               if robot.model.frames[robot.frame_id(k)].parentJoint == yaw_joint]  # fmt: skip
    first = mount_pairs(robot.model)[0][1]  # (mobile_base, the first moving link)
    return (*on_base, first)


def _placed(g: parts.PartGeom, q: np.ndarray, margin: float) -> Primitive:
    """A part of the base as a world primitive at the base pose of q, grown by `margin`."""
    c, s = np.cos(q[2]), np.sin(q[2])
    quat = (float(np.cos(q[2] / 2)), 0.0, 0.0, float(np.sin(q[2] / 2)))
    x, y, z = g.pos
    pos = (float(q[0] + c * x - s * y), float(q[1] + s * x + c * y), float(z))
    size = tuple(h + margin for h in g.size)
    return Primitive(f"robot/{g.name}", g.shape, size, pos, quat, kind="wall")


def chassis_primitives(q: np.ndarray) -> list[Primitive]:
    """The chassis and the bin on it (not the pedestal the arm stands on: see
    `pedestal_primitive`) as world primitives at the base pose of q, grown by
    CHASSIS_MARGIN_M."""
    return [_placed(g, q, CHASSIS_MARGIN_M) for g in (parts.BASE_GEOMS[0], *parts.bin_geoms())]


def pedestal_primitive(q: np.ndarray) -> Primitive:
    """The pedestal under the arm, grown by CHASSIS_MARGIN_M. The links mounted on it
    (`mount_links`) always overlap it; it is checked against the others only."""
    return _placed(parts.BASE_GEOMS[1], q, CHASSIS_MARGIN_M)


def _links_checker(
    robot: Robot,
    spheres: Spheres,
    active: np.ndarray | None,
    q: np.ndarray | None,
    obstacles: list[Primitive],
    self_pairs: Iterable[tuple[str, str]] = (),
) -> SphereChecker:
    """A checker of `spheres` against `obstacles` that checks no self pair but `self_pairs`
    (the other pairs are the main checker's job)."""
    sphere_robot = sphere_robot_from_robot(robot, spheres, active, q)
    names = list(spheres)
    keep = {frozenset(p) for p in self_pairs}
    every = frozenset(frozenset((a, b)) for a in names for b in names if a != b) - keep
    sphere_robot = dataclasses.replace(sphere_robot, excluded=every)
    return SphereChecker(sphere_robot, environment_from_primitives(obstacles))


def hull_pad_checker(
    robot: Robot,
    spheres: Spheres,
    world: list[Primitive],
    active: np.ndarray | None,
    q: np.ndarray | None,
    obstacle_margin: float,
) -> SphereChecker:
    """The links whose convex hulls bulge past their spheres by more than `obstacle_margin`
    (the UR long links, by up to 30 mm between the motors, where the mesh is concave): their
    spheres grown by `hull_pads` against `world` (the scene's obstacles, grown by the obstacle
    margin already, and the robot's own chassis and bin, grown by CHASSIS_MARGIN_M)."""
    pads = hull_pads(robot, obstacle_margin)
    links = {k: (c, r + pads[k]) for k, (c, r) in spheres.items() if k in pads}
    return _links_checker(robot, links, active, q, world)


def self_pad_checker(robot: Robot, spheres: Spheres, q: np.ndarray) -> SphereChecker:
    """The self pairs where MuJoCo's convex hulls reach past the spheres (the tool and the
    cup folded against the forearm or upper arm: up to 16 mm in 20,000 random poses), with
    the near side's spheres grown by `self_pad`, the arm joints active."""
    arm = np.arange(robot.nq)[robot.arm_slice]
    pairs = [p for p in PADDED_PAIRS if p[0] in spheres and p[1] in spheres]
    named = {a for pair in pairs for a in pair}
    padded, pad = {a for a, _ in pairs}, self_pad(robot)
    table = {
        k: (c, r + pad) if k in padded else (c, r) for k, (c, r) in spheres.items() if k in named
    }
    return _links_checker(robot, table, arm, q, [], pairs)


def pedestal_checker(robot: Robot, spheres: Spheres, q: np.ndarray) -> SphereChecker:
    """The arm's spheres beyond the mount links (and a payload) against the pedestal at q's
    base pose, the arm joints active."""
    arm = np.arange(robot.nq)[robot.arm_slice]
    mounted = mount_links(robot)
    pads = hull_pads(robot, CHASSIS_MARGIN_M)
    moving = {k: (c, _between_motors_padded(c, r, pads.get(k, 0.0)))
              for k, (c, r) in spheres.items() if k not in mounted}  # fmt: skip
    return _links_checker(robot, moving, arm, q, [pedestal_primitive(q)])


def _between_motors_padded(centers: np.ndarray, radii: np.ndarray, pad: float) -> np.ndarray:
    """The radii of a link's spheres, those between its end motors grown by `pad`: a long
    link's hull bulges past its spheres along the tube between the motors, where the mesh is
    concave; the motor spheres themselves hug the mesh (and the shoulder's sit by the pedestal
    at every pose). Between: centres farther than the largest radius from both ends."""
    radii = np.asarray(radii, dtype=float)
    if pad <= 0.0 or len(radii) < 3:
        return radii
    d = np.linalg.norm(np.asarray(centers, dtype=float), axis=1)
    reach = float(radii.max())
    between = (d > d.min() + reach) & (d < d.max() - reach)
    return radii + pad * between
