"""The pick planner: every planning question one pick asks, answered against the same model.

Checkers are built per target fruit (every other fruit still hanging is an obstacle; the target
is not, since the cup must touch it). Arm plans hold the base where it stands; stance search
moves base and arm together; the base drives with the arm folded at home.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from picksim.planner.arm.problem import PlanProblem, PlanResult
from picksim.planner.budget import Budget, Status
from picksim.planner.collision.bounded_cache import BoundedCache
from picksim.planner.collision.environment import Environment, environment_from_primitives
from picksim.planner.collision.sphere_checker import SphereChecker
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD, AllOf
from picksim.planner.pick.base_footprint import FootprintChecker, WholeBodyChecker
from picksim.planner.pick.base_path import BasePlanner
from picksim.planner.pick.cartesian import cartesian_line
from picksim.planner.pick.drop import BinFruit, drop_configuration
from picksim.planner.pick.robot_body import (
    chassis_primitives,
    hull_pad_checker,
    pedestal_checker,
    self_pad_checker,
)
from picksim.planner.pick.stance import CONTACT_DEPTH_M
from picksim.planner.pick.stance_search import StanceSearch
from picksim.planner.registry import make_planner
from picksim.robots.ik import IKSolver
from picksim.robots.robot import Robot
from picksim.scenes.geometry import segment_pose
from picksim.scenes.model import Fruit, Primitive, Scene, Vec3

ARM_PLAN_EXPANSIONS = 5000
"""The arm planner's budget in lattice expansions: the outcome of a query depends on the work
done, never on how busy the machine is. A retry after a failure may ask for a multiple
(`effort`; RETRY_EFFORT)."""
RETRY_EFFORT = 4
"""The budget multiple of a retry: 4 x 5000 fits RRT-Connect's own cap (20000 iterations)."""
ARM_PLAN_SAFETY_S = 60.0
"""A wall-clock cap far above normal use (a query takes milliseconds to a second): only a safety
net. When it fires the query counts in `safety_net_hits`, since its outcome then depends on
the machine."""
OBSTACLE_MARGIN_M = 0.015
"""Obstacles are inflated by this much for planning. The spheres contain the link meshes, but
MuJoCo collides each mesh's convex hull, which bulges past the mesh where it is concave; the
timed trajectory also deviates from the checked path by a few millimetres. (The checker's own
margin would also apply to self pairs, where conservative spheres already overlap.)"""


PAYLOAD_MARGIN_M = 0.01
"""Clearance kept around a held fruit. MuJoCo collides the fruit as the exact sphere it is (no
convex-hull bulge to cover), so only the tracking error counts, amplified by the fruit's lever
arm at the end of the chain."""
PAYLOAD_LINK = "tool"


@dataclass(frozen=True)
class Payload:
    """What the cup holds, as one sphere fixed to the tool: its centre in the `tool` frame and
    its radius (the fruit as MuJoCo holds it, read from the suction weld)."""

    center: tuple[float, float, float]
    radius: float


def inflated(p: Primitive, margin: float) -> Primitive:
    """The primitive grown by `margin` on every side (box corners: slightly more)."""
    if p.shape == "box":
        size = tuple(h + margin for h in p.size)
    else:
        size = (p.size[0] + margin, *(h + margin for h in p.size[1:]))
    return dataclasses.replace(p, size=size)


CHECKER_CACHE = 64
"""Checkers kept for reuse (least recently used dropped first). Was 8: the visit plan asks
each fruit's stance tests in turn (a checker per target fruit, 16 in an orchard episode), so
every ask rebuilt them (292 builds, 3.1 s of orchard 0's 25 s); at 64, 15.0 s instead of 19.5,
the same metrics, +14 MB."""
FLOOR_BEYOND_M = 2.0
"""The ground slab reaches this far past the drivable floor (the arm reaches past its edge)."""


@dataclass(frozen=True)
class SwayingFruit(Fruit):
    """A hanging fruit seen swaying: its centre anywhere on the line pos - sway .. pos + sway
    (the envelope a tracker watching it for a period estimates), which the planner keeps the
    robot clear of. A fruit the planner sees where it is at one instant can be twice the
    amplitude away a second later (orchard seeds 10715 and 10717 at sway 0.04: the held fruit
    and the wrist touched swaying neighbours the plan had passed with its 15 mm margin)."""

    sway: Vec3 = (0.0, 0.0, 0.0)


def fruit_obstacle(fruit: Fruit) -> Primitive:
    """A hanging fruit as an obstacle: a sphere, or for a `SwayingFruit` the capsule its
    sway sweeps."""
    name = f"fruit/{fruit.name}"
    half = np.asarray(getattr(fruit, "sway", (0.0, 0.0, 0.0)), dtype=float)
    if not half.any():
        return Primitive(name, "sphere", (fruit.radius,), fruit.pos, kind="fruit")
    pos = np.asarray(fruit.pos, dtype=float)
    centre, quat, length = segment_pose(pos - half, pos + half)
    return Primitive(name, "capsule", (fruit.radius, length), centre, quat, kind="fruit")


@dataclass
class StageTimer:
    seconds: dict[str, float]

    def add(self, stage: str, dt: float) -> None:
        self.seconds[stage] = self.seconds.get(stage, 0.0) + dt


class PickPlanner(StanceSearch):
    def __init__(self, robot: Robot, scene: Scene, arm_planner: str, seed: int,
                 arm_options: Mapping[str, Any] | None = None) -> None:  # fmt: skip
        """`arm_options` go to `make_planner` (e.g. {"step": 0.2}; ValueError if unknown)."""
        self.robot = robot
        self.scene = scene
        self.arm_planner_name = arm_planner
        self.arm_planner = make_planner(arm_planner, **dict(arm_options or {}))
        self.seed = seed
        self.ik = IKSolver(robot)
        self.spheres = robot.spheres
        # Against obstacles the chassis is checked as a box (base_footprint), not as spheres.
        self._arm_spheres = {
            k: (self.spheres.centers[k], self.spheres.radii[k])
            for k in self.spheres.links
            if k != "mobile_base"
        }
        self.base = BasePlanner(scene, robot.home_arm_q)
        self.timer = StageTimer({})
        # A ground bin is planned around as its whole box (conservative: the arm never enters).
        self._bins = [
            Primitive(f"bin/{b.name}", "box", b.half_extents, b.pos, kind="wall")
            for b in scene.bins
        ]
        self._queries = 0
        self._static_world: list[Primitive] | None = None
        f = scene.floor
        self._floor = Primitive(
            "floor",
            "box",
            ((f.xmax - f.xmin) / 2 + FLOOR_BEYOND_M, (f.ymax - f.ymin) / 2 + FLOOR_BEYOND_M, 0.05),
            ((f.xmin + f.xmax) / 2, (f.ymin + f.ymax) / 2, -0.05),
            kind="wall",
        )
        """The ground as a slab under z = 0 (MuJoCo's floor plane): the cup must not dig in."""
        self._chassis: AllOf | None = None
        self._checkers: BoundedCache[object] = BoundedCache(CHECKER_CACHE, lru=True)
        self.safety_net_hits = 0
        """Arm queries stopped by ARM_PLAN_SAFETY_S rather than by their work budget."""
        self._base_plans: dict[tuple[float, ...], PlanResult] = {}
        """Base plans made while choosing the last stance, by goal (reused to drive there)."""

    def _obstacles(self, hanging: list[Fruit], target: Fruit | None) -> list[Primitive]:
        """The world grown by OBSTACLE_MARGIN_M: the static part (scene, ground bins, floor
        slab) grown once, the fruit hanging other than `target` now."""
        if self._static_world is None:
            static = [*self.scene.primitives, *self._bins, self._floor]
            self._static_world = [inflated(p, OBSTACLE_MARGIN_M) for p in static]
        others = [fruit_obstacle(f) for f in hanging if target is None or f.name != target.name]
        return [*self._static_world, *(inflated(p, OBSTACLE_MARGIN_M) for p in others)]

    def _bare_obstacles(self, hanging: list[Fruit], target: Fruit | None) -> list[Primitive]:
        """`_obstacles` without the margin: the shapes MuJoCo's geoms are."""
        others = [fruit_obstacle(f) for f in hanging if target is None or f.name != target.name]
        return [*self.scene.primitives, *self._bins, self._floor, *others]

    def _cached(self, key: tuple, build):
        """Checkers are pure functions of their world; the same world asked again (the same
        fruit where they were, the same base pose) reuses the one built (10-100 ms each)."""
        return self._checkers.get(key, build)

    @staticmethod
    def _world_key(hanging: list[Fruit], target: Fruit | None) -> tuple:
        skip = None if target is None else target.name
        return tuple((f.name, f.pos, f.radius, getattr(f, "sway", None)) for f in hanging
                     if f.name != skip)  # fmt: skip

    def world_environment(self, hanging: list[Fruit], target: Fruit | None) -> Environment:
        """The planning world (`_obstacles`: margins included) packed for distance queries
        about things other than the robot (where a released fruit falls)."""
        key = ("env", self._world_key(hanging, target))
        return self._cached(key, lambda: environment_from_primitives(
            self._obstacles(hanging, target)))  # fmt: skip

    def bare_environment(self, hanging: list[Fruit], target: Fruit | None) -> Environment:
        """`world_environment` without the margin, for exact distances (the held fruit's,
        `way_back_clear`): a box grown by the margin keeps square edges and corners, and the
        distance to it, plus the margin, falls short of the true one by up to 6 mm beside an
        edge and 11 mm beside a corner."""
        key = ("bare env", self._world_key(hanging, target))
        return self._cached(key, lambda: environment_from_primitives(
            self._bare_obstacles(hanging, target)))  # fmt: skip

    def whole_body_checker(
        self, hanging: list[Fruit], target: Fruit | None, payload: Payload | None = None
    ) -> WholeBodyChecker:
        """All nine joints: arm spheres vs world and each other, chassis as a box vs the floor;
        with a `payload`, the fruit in the cup too (a drive carrying it, `BinDrops`).
        (Arm vs chassis needs the arm to move relative to the base: `arm_checker` checks it.)"""
        key = ("whole", self._world_key(hanging, target), payload)
        return self._cached(key, lambda: self._whole_body_checker(hanging, target, payload))

    def _whole_body_checker(self, hanging: list[Fruit], target: Fruit | None,
                            payload: Payload | None):  # fmt: skip
        world = self._obstacles(hanging, target)
        return WholeBodyChecker(
            AllOf(
                SphereChecker.from_robot(self.robot, self._spheres_with(payload), world),
                hull_pad_checker(
                    self.robot, self._arm_spheres, world, None, None, OBSTACLE_MARGIN_M
                ),
            ),
            FootprintChecker(
                self.scene, [f for f in hanging if target is None or f.name != target.name]
            ),
        )

    def arm_checker(
        self,
        q: np.ndarray,
        hanging: list[Fruit],
        target: Fruit | None,
        extra: tuple[Primitive, ...] = (),
        payload: Payload | None = None,
    ) -> AllOf:
        """The six arm joints with the base held at q's: arm spheres against the world and
        against the chassis and bin as the exact boxes they are, placed at the base pose.
        A `payload` (the fruit in the cup) moves with the tool and must stay clear too: the
        fruit drags the wrist along if it catches a branch. The long links' hull pads
        (`hull_pad_checker`) hold against the chassis and bin too: orchard seed 7037 ran the
        upper arm's hull 0.5 mm into the bin's front wall with only CHASSIS_MARGIN_M between
        its spheres and the wall."""
        base = tuple(float(x) for x in np.asarray(q)[self.robot.base_slice])
        key = ("arm", base, self._world_key(hanging, target), tuple(extra), payload)
        arm = np.arange(self.robot.nq)[self.robot.arm_slice]
        full = np.asarray(q, dtype=float).copy()

        def build() -> SphereChecker:
            world = [*self._obstacles(hanging, target), *chassis_primitives(full), *extra]
            spheres = self._spheres_with(payload)
            return AllOf(
                SphereChecker.from_robot(
                    self.robot, spheres, world, active_joints=arm, base_q=full
                ),
                pedestal_checker(self.robot, spheres, full),
                self_pad_checker(self.robot, spheres, full),
                hull_pad_checker(
                    self.robot,
                    spheres,
                    [*self._obstacles(hanging, target), *chassis_primitives(full)],
                    arm,
                    full,
                    OBSTACLE_MARGIN_M,
                ),
            )

        return self._cached(key, build)

    def chassis_clear(self, q: np.ndarray) -> bool:
        """The arm at q clear of the chassis, pedestal and bin (and of itself): `arm_checker`'s test
        against the robot's own boxes, made in the base frame with one checker built once
        (building a checker per base pose cost 10-20 ms, most of the stance search's time)."""
        arm_q = np.asarray(q)[self.robot.arm_slice][None]
        return bool(self._chassis_checker().valid(arm_q)[0])

    def _chassis_checker(self) -> AllOf:
        """`chassis_clear`'s checker (arm joints only, the robot's boxes in the base frame)."""
        if self._chassis is None:
            arm = np.arange(self.robot.nq)[self.robot.arm_slice]
            origin = np.zeros(self.robot.nq)
            self._chassis = AllOf(
                SphereChecker.from_robot(
                    self.robot, self._arm_spheres, chassis_primitives(origin), arm, origin
                ),
                pedestal_checker(self.robot, self._arm_spheres, origin),
                self_pad_checker(self.robot, self._arm_spheres, origin),
                hull_pad_checker(
                    self.robot,
                    self._arm_spheres,
                    chassis_primitives(origin),
                    arm,
                    origin,
                    OBSTACLE_MARGIN_M,
                ),
            )
        return self._chassis

    def held_payload(self, fruit: Fruit) -> Payload:
        """`fruit` as the cup will hold it: on the tool's axis, CONTACT_DEPTH_M past the TCP
        (as the suction weld takes it)."""
        tool = self.robot.model.frames[self.robot.frame_id(PAYLOAD_LINK)].placement
        tcp = self.robot.model.frames[self.robot.tcp_frame_id].placement
        offset = (tool.inverse() * tcp).translation
        axis = offset / np.linalg.norm(offset)
        center = offset + axis * (fruit.radius - CONTACT_DEPTH_M)
        return Payload(tuple(float(x) for x in center), fruit.radius)

    def _spheres_with(self, payload: Payload | None) -> dict:
        """The arm's spheres, plus the payload on the tool. The obstacles are inflated by
        OBSTACLE_MARGIN_M; the payload sphere is sized so that its clearance from them is
        PAYLOAD_MARGIN_M instead (from the chassis and bin, grown by CHASSIS_MARGIN_M, it is
        PAYLOAD_MARGIN_M - OBSTACLE_MARGIN_M + CHASSIS_MARGIN_M)."""
        if payload is None:
            return self._arm_spheres
        centers, radii = self._arm_spheres[PAYLOAD_LINK]
        r = payload.radius + PAYLOAD_MARGIN_M - OBSTACLE_MARGIN_M
        out = dict(self._arm_spheres)
        out[PAYLOAD_LINK] = (
            np.vstack([centers, np.asarray(payload.center, dtype=float)[None]]),
            np.append(radii, max(r, 1e-3)),
        )
        return out

    def base_path(self, q: np.ndarray, base_goal: np.ndarray, hanging: list[Fruit],
                  payload: Payload | None = None) -> PlanResult:  # fmt: skip
        """Base waypoints from q's base to `base_goal`, the arm at home (holding `payload`, if
        given: then the fruit in the cup is checked along the drive too)."""
        t0 = time.perf_counter()
        cached = self._base_plans.get(tuple(np.round(np.asarray(base_goal)[:3], 9)))
        if (
            payload is None
            and cached is not None
            and cached.solved
            and np.allclose(cached.waypoints[0], q[:3], atol=0.02)
        ):
            self.timer.add("base", time.perf_counter() - t0)
            return cached
        checker = self.whole_body_checker(hanging, None, payload)
        out = self.base.plan(q, base_goal, checker)
        self.timer.add("base", time.perf_counter() - t0)
        return out

    def arm_path(
        self,
        q: np.ndarray,
        arm_goal: np.ndarray,
        hanging: list[Fruit],
        target: Fruit | None,
        payload: Payload | None = None,
        effort: int = 1,
    ) -> PlanResult:
        """A collision-free arm path (K, 6) from q's arm to `arm_goal`, base held at q's base
        (carrying `payload`, if given), on `effort` x ARM_PLAN_EXPANSIONS of work; where there
        is none, to the same placement with a joint a turn round (`Robot.arm_turns`), on as
        much again (the path then ends there)."""
        checker = self.arm_checker(q, hanging, target, payload=payload)
        goal = np.asarray(arm_goal, dtype=float)
        out = self._arm_query(checker, q[self.robot.arm_slice], goal, effort)
        if out.status in (Status.NO_PATH, Status.BUDGET_EXHAUSTED):
            turns = self.robot.arm_turns(goal.reshape(-1, len(self.home))[0])
            if len(turns):
                retry = self._arm_query(checker, q[self.robot.arm_slice], turns, effort)
                if retry.solved:
                    out = retry
        return out

    def _arm_query(self, checker, start: np.ndarray, goals: np.ndarray, effort: int):
        """One arm planner query on `effort` x ARM_PLAN_EXPANSIONS, seeded by its count."""
        t0 = time.perf_counter()
        self._queries += 1
        problem = PlanProblem(
            checker=checker,
            start=start,
            goals=goals,
            budget=Budget(effort * ARM_PLAN_EXPANSIONS, ARM_PLAN_SAFETY_S),
            seed=self.seed * 1000 + self._queries,
        )
        out = self.arm_planner.plan(problem)
        elapsed = time.perf_counter() - t0
        if elapsed >= ARM_PLAN_SAFETY_S:
            self.safety_net_hits += 1
        self.timer.add("arm", elapsed)
        return out

    def checked_line(
        self,
        q: np.ndarray,
        p_end: np.ndarray,
        axis: np.ndarray,
        hanging: list[Fruit],
        target: Fruit | None,
        payload: Payload | None = None,
        escape: bool = False,
    ) -> tuple[np.ndarray | None, str]:
        """A straight TCP line from q's TCP to `p_end` (tool axis held at `axis`) as joint
        waypoints (K, nq), base held at q's, checked with the arm checker at the dense edge
        resolution: (path, "") or (None, why). With `escape`, a q inside the planning margin
        may be left along a line that never goes deeper into it than q is (`_escapes`)."""
        t0 = time.perf_counter()
        line, why = cartesian_line(self.ik, q, np.asarray(p_end, dtype=float), axis)
        if line is not None:
            arm = self.robot.arm_slice
            checker = self.arm_checker(q, hanging, target, payload=payload)
            ok = checker.edges_valid(line[:-1, arm], line[1:, arm], DEFAULT_EDGE_RESOLUTION_RAD)
            if not np.all(ok) and not (escape and _escapes(checker, line[:, arm])):
                line, why = None, f"line in collision at {int(np.argmin(ok)) + 1}/{len(ok)}"
        self.timer.add("line", time.perf_counter() - t0)
        return line, why

    def drop_configuration(
        self,
        q: np.ndarray,
        hanging: list[Fruit],
        fruit: Fruit,
        rng: np.random.Generator,
        payload: Payload | None = None,
        contents: Sequence[BinFruit] = (),
        exclude: Sequence[np.ndarray] = (),
    ) -> np.ndarray | None:
        """Arm joints holding the fruit over the lowest free spot of the bin (`drop`), none
        of those in `exclude`."""
        return drop_configuration(self, q, hanging, fruit, rng, payload, contents, exclude)

    @property
    def home(self) -> np.ndarray:
        return self.robot.home_arm_q.copy()


def _escapes(checker, arm_path: np.ndarray) -> bool:
    """Whether `arm_path` (K, 6), sampled at the dense edge resolution, starts inside the
    planning margin, never goes deeper into it than it starts, and ends out of it: the way
    out for an arm that the approach's re-aims at a swaying fruit left within
    OBSTACLE_MARGIN_M of a leaf (orchard 20003 at sway 0.04: apple_0_3_0's cup 3.2 mm inside
    the margin, 11.8 mm from the leaf; every escape line from there was refused at its first
    step, and the fruit let go)."""
    steps = np.ceil(np.abs(np.diff(arm_path, axis=0)).max(axis=1) / DEFAULT_EDGE_RESOLUTION_RAD)
    samples = [arm_path[:1]]
    for a, b, n in zip(arm_path[:-1], arm_path[1:], steps.astype(int)):
        t = np.arange(1, max(n, 1) + 1)[:, None] / max(n, 1)
        samples.append(a + t * (b - a))
    clearance = checker.clearance(np.vstack(samples))
    deeper = clearance < clearance[0] - 1e-4
    return bool(clearance[0] < 0.0 and clearance[-1] >= 0.0 and not deeper.any())
