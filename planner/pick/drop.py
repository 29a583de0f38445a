"""Where to let go of a picked fruit: a spot over the base's bin, and the arm holding it there.

Fruit released over the middle of the bin land on each other: measured in MuJoCo (16 fruit of
one scene dropped one by one at the bin's centre from 0.2 m over the rim), orchard seeds 1005
and 1013 kept only 9 and 10 of 16, the rest stacked into a balancing tower above the rim or
bounced out (over the front wall, where a fruit wedges against the arm's pedestal). Dropped at
the lowest spot of the pile instead (`drop_spots`), all 16 landed on seeds 1005, 1013, 1022
and 1030 from 0.08 and 0.2 m. The pile is what the bin holds now (`BinFruit`: where each fruit
lies, in the base frame, as a camera over the bin would see it).

May import planner, robots and scenes; never mujoco or rerun.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from picksim.planner.arm.timing import joint_move_s
from picksim.planner.collision.environment import Environment, points_clearance
from picksim.robots import parts
from picksim.robots.ik import IKTarget
from picksim.scenes.model import Fruit, Primitive

if TYPE_CHECKING:
    from picksim.planner.pick.pick_planner import Payload, PickPlanner

COLUMN_CLEARANCE_M = 0.01
DROP_HEIGHTS_M = (0.2, 0.3, 0.4)
"""Heights of the fruit's bottom above the bin's rim at the release, tried lowest first at
every spot before the next: 16 fruit released at rest over the lowest spot (orchard seeds 1005,
1013, 7113) all land from 0.2 m and from 0.3 m (15 on 7113 with the spots one radius from the
walls), 5-11 from 0.4 m."""
DROP_WIDE_SEEDS = 16
"""Random IK seeds per height when the usual drop seeds give no free pose."""
SPOTS_PER_SIDE = 3
"""The bin's floor is split into SPOTS_PER_SIDE x SPOTS_PER_SIDE drop spots..."""
WALL_GAP_M = 0.02
"""...whose fruit falls this far clear of the walls: a corner spot one radius from two walls
(the fruit grazing both) bounced the fruit over the rim (orchard seed 7113, apple_1_3_1,
released 0.3 m over the rim, landed 0.2 m beside the base)."""
DROP_SPOTS_TRIED = 3
"""Spots tried, lowest pile first, before the drop is given up."""
EXCLUDE_RAD = 0.05
"""Two drop configurations closer than this (max-norm) are the same one to `exclude`."""
FALL_STEP_M = 0.01
"""The released fruit's fall, from where the cup lets go to the bin's rim, is checked against
the world (branches, leaves, hanging fruit: the planning world, margins included) at fruit
centres this far apart. Orchard seeds 9232 and 9245 (three fruit) released over the bin with
a leaf 4-8 cm under the fruit: it struck the leaf and bounced over the bin's back wall. The
arm's side of the fall is the column in the arm checker (`drop_configuration`)."""


@dataclass(frozen=True)
class BinFruit:
    """A fruit lying in the bin: its centre in the `mobile_base` frame and its radius."""

    center: tuple[float, float, float]
    radius: float


def drop_spots(radius: float, contents: Sequence[BinFruit] = ()) -> list[np.ndarray]:
    """Drop spots (x, y in the `mobile_base` frame) over the bin for a fruit of `radius`, where
    it would come to rest lowest first (on the floor, or on the fruit already there: the height
    at which a falling sphere first touches one), ties nearest the bin's centre first."""
    center, half = parts.bin_inner_box()
    floor = center[2] - half[2]
    spots = []
    inset = radius + WALL_GAP_M
    for gx in np.linspace(-half[0] + inset, half[0] - inset, SPOTS_PER_SIDE):
        for gy in np.linspace(-half[1] + inset, half[1] - inset, SPOTS_PER_SIDE):
            xy = np.array([center[0] + gx, center[1] + gy])
            rest = floor + radius
            for f in contents:
                reach = radius + f.radius
                d2 = float(np.sum((np.asarray(f.center[:2]) - xy) ** 2))
                if d2 < reach * reach:
                    rest = max(rest, f.center[2] + float(np.sqrt(reach * reach - d2)))
            spots.append(((round(rest, 4), round(float(np.hypot(gx, gy)), 4)), xy))
    spots.sort(key=lambda s: s[0])
    return [xy for _, xy in spots]


def drop_configuration(
    planner: PickPlanner,
    q: np.ndarray,
    hanging: list[Fruit],
    fruit: Fruit,
    rng: np.random.Generator,
    payload: Payload | None = None,
    contents: Sequence[BinFruit] = (),
    exclude: Sequence[np.ndarray] = (),
) -> np.ndarray | None:
    """Arm joints holding the fruit over a spot of the base's bin, cup pointing down, such that
    the arm is collision-free AND clear of the fruit's fall: a vertical column from under the
    fruit down to the bin's rim is an obstacle too (an arm folded under the drop point would
    catch the fruit); so is the `payload`, the fruit in the cup. The lowest of DROP_HEIGHTS_M
    that works at any spot, spots lowest pile first (`drop_spots`); there, of the poses found,
    the one the arm reaches soonest from `q` (`joint_move_s`). Arm configurations within
    EXCLUDE_RAD of one in `exclude` (ones the arm planner found no path to) do not count."""
    spots = drop_spots(fruit.radius, contents)[:DROP_SPOTS_TRIED]
    for height in DROP_HEIGHTS_M:
        for spot in spots:
            arm = _drop_at(planner, q, hanging, fruit, rng, payload, spot, exclude, (height,))
            if arm is not None:
                return arm
    return None


def fall_clear(world: Environment, xy: np.ndarray, top_z: float, bottom_z: float,
               radius: float) -> bool:  # fmt: skip
    """Whether a fruit of `radius` falling straight down at `xy`, its centre from `top_z` to
    `bottom_z`, stays clear of everything in `world` (FALL_STEP_M apart, both ends in)."""
    n = max(1, int(np.ceil((top_z - bottom_z) / FALL_STEP_M)))
    z = np.linspace(top_z, bottom_z, n + 1)
    points = np.column_stack([np.full(n + 1, xy[0]), np.full(n + 1, xy[1]), z])
    return bool(np.all(points_clearance(points, world) >= radius))


def _excluded(arm: np.ndarray, exclude: Sequence[np.ndarray]) -> bool:
    return any(float(np.max(np.abs(arm - e))) < EXCLUDE_RAD for e in exclude)


def _drop_at(planner, q, hanging, fruit, rng, payload, spot, exclude,
             heights) -> np.ndarray | None:  # fmt: skip
    robot = planner.robot
    center, half = parts.bin_inner_box()
    c, s = np.cos(q[2]), np.sin(q[2])
    xy = q[:2] + np.array([c * spot[0] - s * spot[1], s * spot[0] + c * spot[1]])
    # The column stops above the base's own spheres (they cover the bin's walls), which a
    # column reaching into them would hit in every configuration.
    spheres = planner.spheres
    base_top = spheres.centers["mobile_base"][:, 2] + spheres.radii["mobile_base"]
    floor_z = max(center[2] + half[2], float(base_top.max())) + COLUMN_CLEARANCE_M
    # Seeds: where the arm is, and home facing backwards (pan turned by pi: the bin behind
    # the mount is an easy reach); of their free poses, each turned to its 2 pi equivalents
    # nearest where the arm is (`Robot.arm_turned_toward`: the same placement), the one the
    # arm reaches soonest.
    home = planner.home
    seeds = [np.asarray(q, float)] + [
        robot.configuration(q[0], q[1], q[2], home + [pan, 0, 0, 0, 0, 0])
        for pan in (np.pi, -np.pi, 0.0)
    ]
    hold = fruit.radius + 0.002  # TCP to fruit centre while held
    down = np.array([0.0, 0.0, -1.0])
    checks = []
    here = q[robot.arm_slice]
    arm_limits = robot.limits
    limits = (arm_limits.velocity[robot.arm_slice], arm_limits.acceleration[robot.arm_slice])
    world = planner.world_environment(hanging, fruit)
    rim = center[2] + half[2]
    for height in heights:
        tcp = np.array([xy[0], xy[1], rim + height + 2 * hold])
        if not fall_clear(world, tcp[:2], tcp[2] - hold, rim + fruit.radius, fruit.radius):
            continue
        top = tcp[2] - hold - fruit.radius - 0.01
        column = Primitive(
            "drop_column",
            "cylinder",
            (fruit.radius + 0.01, (top - floor_z) / 2),
            (xy[0], xy[1], (top + floor_z) / 2),
            kind="fruit",
        )
        checker = planner.arm_checker(q, hanging, None, (column,), payload)
        checks.append((tcp, checker))
        found = []
        for seed in seeds:
            res = planner.ik.solve(IKTarget(tcp, axis=down), seed, rng=rng, n_seeds=4)
            arm = robot.arm_turned_toward(res.q[robot.arm_slice], here)
            if res.ok and checker.valid(arm[None])[0] and not _excluded(arm, exclude):
                found.append(arm)
        if found:
            return min(found, key=lambda a: joint_move_s(here, a, *limits))
    # From the usual seeds IK keeps landing on the same one or two arm shapes (over the
    # shoulder, or reaching across the drop point); under a low branch both can fail while
    # other branches of the IK (elbow down, wrist flipped) are free. Seed widely, and of
    # what is free at the lowest height take the pose nearest to where the arm is (2-norm:
    # the far ones are the ones the arm planner fails to reach in its budget).
    for tcp, checker in checks:
        found = []
        for _ in range(DROP_WIDE_SEEDS):
            seed = q.copy()
            seed[robot.arm_slice] = rng.uniform(-np.pi, np.pi, 6)
            res = planner.ik.solve(IKTarget(tcp, axis=down), seed, rng=rng, n_seeds=1)
            arm = robot.arm_turned_toward(res.q[robot.arm_slice], here)
            if res.ok and checker.valid(arm[None])[0] and not _excluded(arm, exclude):
                found.append(arm)
        if found:
            return min(found, key=lambda a: float(np.linalg.norm(a - here)))
    return None
