"""Where the robot stands to pick a fruit: the stance tests every stance must pass, the stay,
fast and wide searches, and the stances the visit plan asks for. A mixin of `PickPlanner` (it
uses the planner's checkers, base planner and IK); split out of pick_planner.py by job,
unchanged.

May import planner, robots and scenes; never mujoco or rerun.
"""

from __future__ import annotations

import dataclasses
import time
import zlib
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from picksim.planner.collision.environment import points_distances
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick.base_footprint import WholeBodyChecker
from picksim.planner.pick.batch_ik import solve_axis
from picksim.planner.pick.stance import (
    ARM_WEIGHT,
    Stance,
    StanceFailure,
    check_candidate,
    find_stance,
    find_stay_stance,
    pregrasp_and_contact,
    toward_home,
)
from picksim.robots.ik import IKTarget
from picksim.scenes.model import Fruit

NO_HOME_PATH = "no arm path from home to the pre-grasp"
"""The drive test's reason when the arm planner finds no path from home to a stance."""
WIDE_IK_SOLVES = 15000
"""Budget of the wide stance search (batched IK solves) when the usual candidates fail. From
the start pose, all fruit hanging, 600 vs 3000: stances for 14 vs 16 fruit of shelf seed 1002
(7.3 vs 8.0 s over its 16 fruit), 13 vs 14 of shelf 1009 (10.2 vs 9.5 s), 13 vs 14 of trellis
1003 (14.0 vs 14.8 s): the oracle's rarer basins (its random arm seeds, level 4) come after
~1500-2000 solves. 3000 vs 15000: trellis seed 10600 (8 fruit), tomato_0_5 was called
unreachable after 3000, where `picksim reach` finds its stance after 7648 solves (extra arm
seeds); 15000 finds and picks it; the other 29 episodes of `picksim eval` over the five
generators, seeds 10600:10606, 8 fruit, are unchanged (a search that fails costs ~0.1 ms a
solve more)."""


WIDE_STANCES_JUDGED = 3
"""Stances of the wide search that may be refused (no arm path from home, on any of its arm
branches) before the search gives up. Shelf 19000 (8 fruit), orange_0_0_0: the one stance
found had a pre-grasp that neither de-astar (100000 expansions) nor RRT-Connect (200000) joined
to home, on any of 3 other arm branches; the fruit was given up."""


OTHER_ARM_SEEDS = 24
"""When the wide search's stance has no arm path from home, arm-only IK from this many seeds
looks for the pre-grasp's other arm branches, the base where it stands; of them up to
OTHER_ARMS_TRIED (nearest home first, `_other_arms`) are judged by every test. Trellis 11202
tomato_0_7 (pan -0.40) and shelf 14202 orange_0_1_3 (UR3, pan -2.96): no path from home to the
branch the oracle's IK met, one to another branch (pan -2.83; -0.44) of the same pre-grasp."""
OTHER_ARMS_TRIED = 3
OTHER_ARM_APART_RAD = 0.2
"""Two arm solutions whose first five joints are all this close are one branch."""


RETREAT_CLEARANCE_M = 0.002
"""What the fruit in the cup keeps from everything along the way back from the contact to the
pre-grasp (the pull and the retreat run along that line; `way_back_clear`): a stance whose
approach line, run back with the fruit held, brings the fruit closer is refused (shelf seeds
9301 and 9305: three oranges were pulled back into the board below them)."""
RETREAT_END_CLEARANCE_M = 0.01
"""...and where the way back ends, the held fruit is this far from everything."""
RETREAT_GRAZE_M = 0.001
"""A held fruit that starts its way back less than RETREAT_CLEARANCE_M from something may come
this much closer to it on the way, never touching it (shelf 24400 at sway 0.06, orange_1_1_1
rested 0.8 mm over its board, and the one way back that passed the arm's checks, its pull
line, dipped to 0.02 mm over the board's front edge; the arm in the margin of the board above,
every escape line was refused at its first step; in MuJoCo that line was run clear)."""


class StanceTests(NamedTuple):
    """What a stance for one fruit must pass (`check_candidate`'s arguments), the robot at the
    configuration it starts from."""

    checker: WholeBodyChecker
    drive: Callable[[np.ndarray], str]
    arm: Callable[[np.ndarray], str]
    line: Callable[[np.ndarray], str]


class StanceSearch:
    """The stance side of `PickPlanner` (see the module docstring)."""

    def _stance_tests(self, fruit: Fruit, q: np.ndarray, hanging: list[Fruit]) -> StanceTests:
        """The whole-body checker (target excluded) and the drive, arm and approach-line tests
        every stance for `fruit` must pass, the robot at q."""
        drive_checker = self.whole_body_checker(hanging, None)

        def drive_check(stance_q: np.ndarray, effort: int = 1) -> str:
            plan = self.base.plan(q, stance_q[:3], drive_checker)
            self._base_plans[tuple(np.round(stance_q[:3], 9))] = plan
            if not plan.solved:
                return plan.reason
            return self._pregrasp_reach(stance_q, hanging, effort)

        def arm_check(stance_q: np.ndarray) -> str:
            # The target fruit is an obstacle here: the arm moves to the pre-grasp with the
            # target in the way (only the approach from there may touch it).
            if not self.chassis_clear(stance_q):
                return "arm touches the base or its bin"
            if not drive_checker.valid(stance_q[None])[0]:
                return "arm touches the target fruit"
            return ""

        def line_check(line: np.ndarray) -> str:
            # the episode checks the approach against the robot's own boxes too (the arm
            # checker); an arm reaching back past its bin (a stance where the base stays)
            # found lines that the whole-body test passed and that check failed
            arm = line[:, self.robot.arm_slice]
            ok = self._chassis_checker().edges_valid(arm[:-1], arm[1:], DEFAULT_EDGE_RESOLUTION_RAD)
            if not np.all(ok):
                return "touches the base or its bin"
            if not self.way_back_clear(line, fruit, hanging):
                return "the fruit, held, would come closer to something on the way back"
            return ""

        return StanceTests(self.whole_body_checker(hanging, fruit), drive_check, arm_check,
                           line_check)  # fmt: skip

    def stance_tests(self, fruit: Fruit, q: np.ndarray, hanging: list[Fruit]) -> StanceTests:
        """The tests every stance for `fruit` must pass, the robot at q (the reachability
        oracle judges its candidates with them too)."""
        return self._stance_tests(fruit, q, hanging)

    def way_back_clear(self, line: np.ndarray, fruit: Fruit, hanging: list[Fruit],
                       payload=None) -> bool:  # fmt: skip
        """Whether the approach `line` (K, nq: pre-grasp to contact), run back with the fruit
        in the cup (the pull, then the retreat), keeps the fruit RETREAT_CLEARANCE_M from
        everything, or, from each thing it hangs closer to than that (an orange 1 mm over its
        shelf board), never brings it more than RETREAT_GRAZE_M closer than it hangs, nor into
        it, nor deeper into what it starts inside (thing by thing: orchard 24101 at
        sway 0.03, UR10, apple_1_2_1 hung 28 mm inside a swaying neighbour's envelope, and a
        way back that took it 7 mm into a leaf passed on that); and ends (at the pre-grasp
        distance) RETREAT_END_CLEARANCE_M clear: the held fruit sags in the cup by a few mm,
        and one drawn back level over its board drags on it. Checked at the line's samples
        and their midpoints, the fruit where `payload` (a `Payload`; default `held_payload`,
        where the cup will take it) puts it, against the world without margins (exact
        distances, `bare_environment`)."""
        line = np.asarray(line, dtype=float)
        qs = np.vstack([line, 0.5 * (line[:-1] + line[1:])]) if len(line) > 1 else line
        held = self.held_payload(fruit) if payload is None else payload
        points = self.held_centers(qs, held)
        gap = points_distances(points, self.bare_environment(hanging, fruit)) - held.radius
        hangs = gap[len(line) - 1]  # the contact: where the fruit is on its stem
        lifted = bool(np.all(gap[0] >= RETREAT_END_CLEARANCE_M))  # at the pre-grasp distance
        graze = np.maximum(hangs - RETREAT_GRAZE_M, 0.0)  # near it: a little closer, not in
        floor = np.where(hangs >= RETREAT_CLEARANCE_M, RETREAT_CLEARANCE_M,
                         np.where(hangs >= 0.0, graze, hangs))  # fmt: skip
        return lifted and bool(np.all(gap >= floor - 1e-4))

    def held_centers(self, qs: np.ndarray, payload) -> np.ndarray:
        """(K, 3) world centres of the fruit held as `payload` (a `Payload`) at the robot
        configurations qs (K, nq)."""
        tool = self.robot.frame_id("tool")
        center = np.asarray(payload.center, dtype=float)
        data = self.robot.model.createData()
        points = np.empty((len(qs), 3))
        for k, q in enumerate(np.atleast_2d(qs)):
            pin.framesForwardKinematics(self.robot.model, data, q)
            points[k] = data.oMf[tool].act(center)
        return points

    def _find(self, fruit: Fruit, q: np.ndarray, tests: StanceTests, rng: np.random.Generator,
              drive_check=None, max_candidates: int = 40) -> Stance | StanceFailure:  # fmt: skip
        return find_stance(
            self.ik, np.array(fruit.pos), fruit.radius, q, tests.checker, self.base.base_ok, rng,
            self.base.distance_field(q[:2]), drive_check, tests.arm, max_candidates, tests.line,
        )  # fmt: skip

    def _stay(self, fruit: Fruit, q: np.ndarray, tests: StanceTests, rng: np.random.Generator,
              drive_check=None) -> Stance | StanceFailure:  # fmt: skip
        return find_stay_stance(
            self.ik, np.array(fruit.pos), fruit.radius, q, tests.checker, self.base.base_ok, rng,
            drive_check, tests.arm, tests.line,
        )  # fmt: skip

    def stay_stance(
        self,
        fruit: Fruit,
        q: np.ndarray,
        hanging: list[Fruit],
        rng: np.random.Generator,
        drive: bool = True,
    ) -> Stance | StanceFailure:
        """A stance with the base at q's pose (`find_stay_stance`); `drive=False` skips the
        drive test (the base plan and the arm's path from home: the visit plan's cheap
        question "could fruit share this stance?")."""
        tests = self._stance_tests(fruit, q, hanging)
        return self._stay(fruit, q, tests, rng, tests.drive if drive else None)

    def plan_stance(self, fruit: Fruit, q: np.ndarray, hanging: list[Fruit],
                    rng: np.random.Generator, partner: Fruit | None = None,
                    max_candidates: int = 40) -> Stance | StanceFailure:  # fmt: skip
        """A stance for the visit plan: every test but the drive (the base plan and the arm's
        path from home are checked when its fruit comes up, from where the robot is then);
        with a `partner`, only a stance from which the arm reaches the partner as well."""
        arm = self.robot.arm_slice

        def shares(stance_q: np.ndarray) -> str:
            if partner is None:
                return ""
            base_q = np.asarray(stance_q, dtype=float).copy()
            base_q[arm] = self.home
            found = self.stay_stance(partner, base_q, hanging, rng, drive=False)
            return "" if isinstance(found, Stance) else f"{partner.name} out of the arm's reach"

        tests = self._stance_tests(fruit, q, hanging)
        return self._find(fruit, q, tests, rng, shares, max_candidates)

    def stance(
        self,
        fruit: Fruit,
        q: np.ndarray,
        hanging: list[Fruit],
        rng: np.random.Generator,
        planned: Stance | None = None,
        stay_first: bool = True,
    ) -> Stance | StanceFailure:
        """Where to stand to pick `fruit`, the robot at q: the base where it is, if the arm
        reaches the fruit from there; else `planned` (the visit plan's), if it still passes
        every test; else the search (`find_stance`, then the wide search). With
        `stay_first=False` (the visit plan drives to this fruit: its arm is quicker from a
        stance of its own), the base where it is comes after the search, before the wide
        search: never is a fruit called unreachable that the arm reaches from there."""
        t0 = time.perf_counter()
        tests = self._stance_tests(fruit, q, hanging)
        self._base_plans = {}
        if stay_first:
            out = self._stay(fruit, q, tests, rng, tests.drive)
        else:
            out = StanceFailure("the base where it stands comes last", 0, 0)
        if not isinstance(out, Stance) and planned is not None:
            line, _ = check_candidate(
                self.ik, planned.q_pregrasp, planned.contact_point, planned.axis, tests.checker,
                self.base.base_ok, tests.drive, tests.arm, tests.line,
            )  # fmt: skip
            if line is not None:
                out = dataclasses.replace(planned, approach=line)
        if not isinstance(out, Stance):
            out = self._find(fruit, q, tests, rng, tests.drive)
        if not isinstance(out, Stance) and not stay_first:
            stayed = self._stay(fruit, q, tests, rng, tests.drive)
            if isinstance(stayed, Stance):
                out = stayed
        if isinstance(out, StanceFailure) and WIDE_IK_SOLVES > 0:
            out = self._wide_stance(fruit, q, hanging, out, tests)
        self.timer.add("stance", time.perf_counter() - t0)
        return out

    def pregrasp_path(self, stance_q: np.ndarray, hanging: list[Fruit], effort: int = 1):
        """The arm's path from home, folded over the stance's base pose, to the stance's
        pre-grasp (every fruit, the target too, an obstacle): the motion the episode runs
        once the base is there."""
        start = np.asarray(stance_q, dtype=float).copy()
        arm = self.robot.arm_slice
        start[arm] = self.home
        return self.arm_path(start, stance_q[arm], hanging, None, None, effort)

    def _pregrasp_reach(self, stance_q: np.ndarray, hanging: list[Fruit], effort: int = 1) -> str:
        """Why the arm, folded at home over the stance's base pose, has no path to the stance's
        pre-grasp ("" if it has one, `pregrasp_path`). An IK solution can sit in a pocket of
        the free space that the arm cannot enter from home with the base held there."""
        plan = self.pregrasp_path(stance_q, hanging, effort)
        if plan.solved:
            return ""
        return f"{NO_HOME_PATH} ({plan.status.value})"

    def _wide_stance(self, fruit, q, hanging, failure, tests: StanceTests):
        """When the usual candidates all fail: the reachability oracle's search (approach axes
        over the whole sphere, base seeds on rings, more arm seeds; batched IK and exact
        pruning) with the hanging fruit as obstacles, from where the robot is, on a budget
        of WIDE_IK_SOLVES; each stance it finds is judged again by the same tests
        (`check_candidate`), the arm's path from home included, and the search goes on past
        one refused, up to WIDE_STANCES_JUDGED of them."""
        from picksim.planner.pick.pick_planner import RETRY_EFFORT  # they build on this module
        from picksim.planner.pick.reach_oracle import ReachOracle

        # the last candidates there are: their arm path from home is planned on RETRY_EFFORT x
        # the budget, as every stage's second try (shelf seed 9001: the oracle's stance for
        # orange_0_0_3 was refused for "no arm path from home (budget_exhausted)" at 1 x)
        def judged(q: np.ndarray, axis: np.ndarray, contact: np.ndarray):
            return check_candidate(
                self.ik, q, contact, axis, tests.checker, self.base.base_ok,
                lambda stance_q: tests.drive(stance_q, RETRY_EFFORT), tests.arm, tests.line,
            )  # fmt: skip

        refusals: list[str] = []
        lines: list[np.ndarray] = []

        def accept(q: np.ndarray, axis: np.ndarray, contact: np.ndarray):
            line, why = judged(q, axis, contact)  # the oracle's tests, plus the path from home
            if line is None and NO_HOME_PATH in why:
                others = self._other_arms(fruit, q, axis, tests.checker)
                for other in others:
                    line, _ = judged(other, axis, contact)
                    if line is not None:
                        q = other
                        break
                else:
                    why += f"; nor from {len(others)} other arm branches" if others else ""
            if line is None:
                refusals.append(why)
                return None, why
            lines.append(line)
            return q, ""

        wide = ReachOracle(self.robot, self.scene, self.seed, self, WIDE_IK_SOLVES, hanging, q)
        found = wide.reach(fruit, accept, WIDE_STANCES_JUDGED)
        tried = failure.candidates_tried + int(found.why.get("candidates", 0))
        if not found.reachable and not refusals:
            return StanceFailure(failure.reason, tried, failure.ik_failures)
        if not found.reachable:
            more = f" (and {len(refusals) - 1} more stances refused)" if len(refusals) > 1 else ""
            return StanceFailure(f"wide search: {refusals[0]}{more}", tried, failure.ik_failures,
                                 any(NO_HOME_PATH in why for why in refusals))  # fmt: skip
        _, contact = pregrasp_and_contact(np.asarray(fruit.pos, dtype=float), fruit.radius,
                                          found.axis)  # fmt: skip
        arm_motion = float(np.linalg.norm(found.q[self.robot.arm_slice] - self.robot.home_arm_q))
        return Stance(found.q, lines[-1], found.axis, contact, ARM_WEIGHT * arm_motion, tried)

    def _other_arms(
        self, fruit: Fruit, q: np.ndarray, axis: np.ndarray, checker: WholeBodyChecker
    ) -> list[np.ndarray]:
        """Other arm branches for the pre-grasp of whole-body q, the base where q has it, that
        `checker` finds free: up to OTHER_ARMS_TRIED, nearest home first, from OTHER_ARM_SEEDS
        arm-only IK solves (seeds uniform in +-pi from a Generator of the scene seed and the
        fruit's name), told apart by their first five joints (the cup's roll, wrist 3, is
        free)."""
        robot, arm = self.robot, self.robot.arm_slice
        pre, _ = pregrasp_and_contact(np.asarray(fruit.pos, dtype=float), fruit.radius, axis)
        rng = np.random.default_rng([self.seed, zlib.crc32(fruit.name.encode()), 1])
        seen = [q[arm][:5]]
        out = []
        for _ in range(OTHER_ARM_SEEDS):
            seed = np.asarray(q, dtype=float).copy()
            seed[arm] = rng.uniform(-np.pi, np.pi, 6)
            res = solve_axis(self.ik, IKTarget(pre, axis=axis), seed, mode="arm", rng=rng,
                             n_seeds=1)  # fmt: skip
            if not res.ok:
                continue
            other = toward_home(robot, res.q)
            if not checker.valid(other[None])[0]:
                continue
            if any(np.max(np.abs(other[arm][:5] - s)) < OTHER_ARM_APART_RAD for s in seen):
                continue
            seen.append(other[arm][:5])
            out.append(other)
        out.sort(key=lambda c: float(np.linalg.norm(c[arm] - robot.home_arm_q)))
        return out[:OTHER_ARMS_TRIED]
