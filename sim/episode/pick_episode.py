"""The picking episode: for each fruit, plan and execute stance, base drive, arm approach,
suction, pull until the stem gives way, retreat, drop in the bin, and arm home.

A failure at any stage is recorded for that fruit with its reason and the episode moves on to
the next fruit. MuJoCo is the judge: robot contacts with anything but the target fruit make the
pick a failure, and a fruit counts as picked only when its body ends inside the bin's volume.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from picksim.planner.pick.order_names import DEFAULT_ORDER, EPISODE_ORDERS, NEAREST_EACH, UNPLANNED
from picksim.planner.pick.pick_planner import RETRY_EFFORT, PickPlanner
from picksim.planner.pick.stance import Stance, StanceFailure
from picksim.planner.pick.visit_plan import VisitPlan, plan_visits
from picksim.scenes.model import Fruit
from picksim.sim.episode.approach import (
    PULL_SPEED_MPS,
    line_duration,
)
from picksim.sim.episode.bin_drops import RELEASE_WAIT_S, BinDrops
from picksim.sim.episode.contact_monitor import ContactMonitor
from picksim.sim.episode.drive_stage import DriveStage
from picksim.sim.episode.equality import activate_weld_here
from picksim.sim.episode.executor import Executor
from picksim.sim.episode.fruit_outcome import FruitOutcome
from picksim.sim.episode.fruit_view import FruitView
from picksim.sim.episode.guarded_motion import GuardedMotion, backs_out
from picksim.sim.episode.near_fruit import NearFruitMotions
from picksim.sim.episode.stem_monitor import StemMonitor
from picksim.sim.episode.sway import SwayDriver
from picksim.sim.episode.way_back import PULL_DISTANCE_M, WayBackMotions
from picksim.sim.recording.recording import EpisodeRecorder
from picksim.sim.world import World

DETACH_SETTLE_S = 1.0
"""The longest the arm holds still after the stem gave way, for the jolt to die down before
the retreat starts (it ends as soon as every joint is settled: 11 ms a pick on average,
orchard seeds 10000-10005). It was the executor's SETTLE_S, 0.15 s: on orchard seed 12401
with the UR3 (`--robot ur3`), apple_0_1_1's elbow swung back and forth after the release
(0.063, 0.001, 0.063 rad off its command at 0.08, 0.28 and 0.40 s), the retreat began
0.15 s in, 0.05 rad off, and stopped at once, out of its tracking tube; it settles in 0.78 s."""
RETRY_STAGES = ("stance", "base", "pregrasp", "approach")
"""A fruit that fails at one of these stages is still on its stem, the cup never held it: it is
tried once more at the end of the episode (from elsewhere, with neighbours perhaps picked, a
swaying fruit at another phase). An approach that ended off the fruit was not tried again
before: orchard seed 10710, sway 0.04, apple_0_0_0 ("cup missed the fruit by 2.8 cm; no line
to close in again within 2.0 s") and seed 17404, sway 0.03, two-opt, apple_1_1_1 (stopped by
the tracking guard) were each the episode's one miss."""


class PickEpisode(FruitView, NearFruitMotions, WayBackMotions, BinDrops, DriveStage):
    def __init__(
        self,
        world: World,
        planner: str,
        seed: int,
        recorder: EpisodeRecorder | None,
        max_fruits: int | None = None,
        sway_m: float = 0.0,
        planner_options: Mapping[str, Any] | None = None,
        order: str = DEFAULT_ORDER,
    ) -> None:
        if order not in EPISODE_ORDERS:
            raise ValueError(f"unknown order {order!r} (known: {', '.join(EPISODE_ORDERS)})")
        self.world = world
        self.order = order
        self.shares = order != NEAREST_EACH
        """Whether a fruit may be picked from the stance of the one before (every order but
        nearest-each, the baseline that drives to a stance of each fruit's own)."""
        self.visit_plan: VisitPlan | None = None
        self.robot = world.robot
        self.seed = seed
        self.rng = np.random.default_rng(seed)
        self.recorder = recorder
        self.max_fruits = max_fruits
        self.data = world.new_data()
        self.contacts = ContactMonitor(world)
        self.stems = StemMonitor(world)
        self.exec = Executor(world, self.data, self.contacts, self.stems, recorder)
        self.sway = SwayDriver(world, sway_m, np.random.default_rng([seed, 1]))
        if self.sway.active:
            self.exec.hooks.append(self.sway.update)
        self.planner = PickPlanner(self.robot, world.scene, planner, seed, planner_options)
        self.in_bin: set[str] = set()
        self._remaining: list[Fruit] = []  # the fruit not tried yet (`_next_from_here`)
        self._previous: str | None = None  # the fruit tried last
        self._pending: tuple[str, Stance] | None = None  # the next fruit's shared stance
        self._from_drop = False  # the arm was left over the bin, to fold during the drive
        self._at_pregrasp = False  # the drive ended with the arm at the pre-grasp
        self._drop_bases = [self.exec.q()[:3].copy()]  # where drops may be made (`BinDrops`)
        self.held: str | None = None
        self.outcomes: list[FruitOutcome] = []
        self.ik_failures = 0
        self.replans = 0
        self.motion = GuardedMotion(
            world, self.data, self.exec, self.contacts, self.planner, self.others, self._event,
            recorder,
        )  # fmt: skip

    @property
    def planner(self) -> PickPlanner:
        return self._planner

    @planner.setter
    def planner(self, planner: PickPlanner) -> None:
        """The planning model (a test may swap in another: the motions then use it too)."""
        self._planner = planner
        if hasattr(self, "motion"):
            self.motion.planner = planner

    @property
    def contact_stops(self) -> int:
        return self.motion.contact_stops

    @property
    def escapes(self) -> int:
        return self.motion.escapes

    @property
    def tracking_error_max(self) -> float:
        return self.motion.tracking_error_max

    # -- helpers -------------------------------------------------------------------------
    def _event(self, text: str, level: str = "INFO") -> None:
        if self.recorder is not None:
            self.recorder.event(float(self.data.time), text, level)

    def _at_home(self) -> bool:
        arm = self.exec.q()[self.robot.arm_slice]
        arm = self.robot.arm_turned_toward(arm)  # home's placement at any equivalent
        return bool(np.max(np.abs(arm - self.planner.home)) < 1e-2)

    # -- one pick ------------------------------------------------------------------------
    def pick(self, fruit: Fruit) -> FruitOutcome:
        out = FruitOutcome(fruit.name, detach_force_n=fruit.detach_force_n)
        t_start = float(self.data.time)
        self.contacts.new_attempt()
        fruit_geom = self.world.model.geom(f"fruit/{fruit.name}").id
        self.contacts.allow(set())
        out.stage = "stance"
        pending, self._pending = self._pending, None
        if pending is not None and pending[0] == fruit.name:
            stance = pending[1]  # found before the arm left the drop (`_next_from_here`)
        else:
            plan = self.visit_plan
            planned = plan.stances.get(fruit.name) if plan else None
            stay_first = plan.same_group(self._previous, fruit.name) if plan else self.shares
            stance = self.planner.stance(self._at_sway_middle(fruit), self._folded_q(),
                                         self.others(), self.rng, planned, stay_first)  # fmt: skip
        if isinstance(stance, StanceFailure):
            self.ik_failures += stance.ik_failures
            tried = f"({stance.candidates_tried} stances tried)"
            if stance.stance_exists:  # reachable: the arm planner failed, not the fruit
                out.reachable = out.attempted = True
                return self._fail(out, f"{stance.reason} {tried}")
            out.reason = f"unreachable: {stance.reason} {tried}"
            self._event(f"{fruit.name}: {out.reason}", "WARN")
            return out
        assert isinstance(stance, Stance)
        out.reachable = out.attempted = True
        self._event(f"{fruit.name}: stance at base {np.round(stance.q_pregrasp[:3], 2).tolist()}")
        self._at_pregrasp = False
        stages = (
            ("base", lambda: self._drive(stance, out)),
            ("pregrasp", lambda: "" if self._at_pregrasp else self._to_pregrasp(stance, out)),
        )
        for name, stage in stages:
            out.stage = name
            reason = stage()
            if reason:
                return self._fail(out, reason)
        out.stage = "approach"
        self.contacts.allow({fruit_geom})
        reason = self._approach(fruit, stance, out)
        if reason:
            return self._fail(out, reason)
        activate_weld_here(
            self.world.model, self.data, self.world.model.equality(f"suction/{fruit.name}").id
        )
        self._event(f"{fruit.name}: suction on")
        out.stage = "pull"
        self.stems.watch(fruit)
        line = self._pull_line(fruit, stance)
        length = float(np.linalg.norm(np.diff(self.motion.tcp_points(line[[0, -1]]), axis=0)))
        pull_end = min(1.0, PULL_DISTANCE_M / max(length, 1e-9))
        pulled = self.motion.follow_line(
            line,
            line_duration(PULL_DISTANCE_M, PULL_SPEED_MPS),
            out,
            end=pull_end,
            stop=lambda: "detached" if self.stems.detached_at else "",
        )
        out.peak_stem_force_n = self.stems.peak_force_n
        if backs_out(pulled.stopped_by):
            self._release(fruit)
            self.motion.back_out(pulled.executed, f"pull: {pulled.stopped_by}", out)
            return self._fail(out, f"pull: stopped, {pulled.stopped_by}")
        self.motion.held_from = len(self.motion.arm_history)  # the pull: the fruit in the cup
        self.motion.arm_history.append(pulled.executed)
        if self.stems.detached_at is None:
            self._release(fruit)
            return self._fail(
                out,
                f"stem held: peak pull {self.stems.peak_force_n:.1f} N "
                f"< detachment force {fruit.detach_force_n:.1f} N",
            )
        self._event(f"{fruit.name}: stem gave way at {self.stems.peak_force_n:.1f} N")
        out.arm_time_s += self.exec.settle(DETACH_SETTLE_S)  # the jolt of the stem's release
        self.held = fruit.name
        self.contacts.hold(fruit_geom, self.data)  # off its stem: its contacts count now
        payload = self._payload(fruit)
        out.stage = "retreat"
        self._retreated = False
        reason = self._retreat(fruit, line, pulled.progress, length, payload, out)
        if reason:
            return self._fail(out, reason)
        out.stage = "drop"

        def back_off() -> str:  # the rest of the way back along the pull line, if not done yet
            if self._retreated:
                return ""
            return self._retreat(fruit, line, pulled.progress, length, payload, out, True)

        self.contacts.leave_rest()  # drawn back clear of what it rested on
        reason = self._to_drop(fruit, payload, out, back_off)
        if reason:  # recover() lets go of the fruit and waits for it to fall
            return self._fail(out, reason)
        self._release(fruit)
        inside = self._let_fall(fruit)
        if inside:
            self.contacts.add_payload(fruit_geom)
            self.in_bin.add(fruit.name)
        if not inside:
            body = self.world.model.body(f"fruit/{fruit.name}").id
            self._event(f"{fruit.name}: released at {np.round(self.data.xpos[body], 3).tolist()}")
        self.contacts.allow(set())
        out.stage = "home"
        reason = ""
        if inside and self._next_from_here(fruit):
            self._event(f"{fruit.name}: the next fruit is picked from here: not going home")
        elif inside and any(f.name != fruit.name for f in self._remaining):
            self._from_drop = True  # the arm folds home during the next drive (`_drive`)
        else:
            reason = self.motion.move_arm(self.motion.home_here(), out, None, "home")
            if "arm planning failed" in reason:  # as every stage: once more on a larger budget
                reason = self.motion.move_arm(self.motion.home_here(), out, None, "home", None,
                                              RETRY_EFFORT)  # fmt: skip
            if "arm planning failed" in reason:  # the fruit let go: home as after a failure
                self._event(f"{fruit.name}: {reason}; bringing the arm home as after a"
                            " failed pick (planned again, else retraced)", "WARN")  # fmt: skip
                reason = self.recover(None)
            if not reason:
                self.motion.arm_history.clear()
        tally = self.contacts.new_attempt()
        out.contacts, out.max_penetration_m = tally.steps_in_contact, tally.max_penetration_m
        out.touched = sorted(tally.touched)
        if tally.first is not None:
            t, mine, other = tally.first
            self._event(f"{fruit.name}: first contact at {t:.2f} s: {mine} touched {other}", "WARN")
        out.cycle_time_s = float(self.data.time) - t_start
        if not inside:
            return self._fail(out, "fruit did not land in the bin", tally_done=True)
        if out.contacts:
            return self._fail(out, f"robot touched {', '.join(out.touched)}", tally_done=True)
        if reason:
            return self._fail(out, reason, tally_done=True)
        out.picked = True
        out.stage = "done"
        self._event(f"{fruit.name}: picked in {out.cycle_time_s:.1f} s")
        return out

    def recover(self, fruit: Fruit | None) -> str:
        """Bring the arm home after a failed pick (suction off first). A start the planner
        finds in collision is a state to escape, not an error: the executed motions since the
        arm was last home are retraced newest-first, planning home after each. Returns "" when
        the arm is home, else why not (the robot then cannot drive safely)."""
        if fruit is not None and self.held == fruit.name:
            self._release(fruit)
            self.exec.hold(RELEASE_WAIT_S)  # let a dropped fruit fall before it is an obstacle
        scratch = FruitOutcome(fruit.name if fruit is not None else "recover")
        reason = ""
        while not self._at_home():
            reason = self.motion.move_arm(self.motion.home_here(), scratch, None, "recover")
            if not reason:
                break
            if not self.motion.arm_history:
                self._event(f"cannot bring the arm home: {reason}", "ERROR")
                return reason
            self.motion.escapes += 1
            self._event(f"recover: {reason}; retracing the last executed motion", "WARN")
            self.motion.retrace(self.motion.arm_history.pop())
        self.motion.arm_history.clear()
        return ""

    def _fail(self, out: FruitOutcome, reason: str, tally_done: bool = False) -> FruitOutcome:
        if not tally_done:
            tally = self.contacts.attempt
            out.contacts, out.max_penetration_m = tally.steps_in_contact, tally.max_penetration_m
            out.touched = sorted(tally.touched)
        out.reason = reason
        self._event(f"{out.name}: failed at {out.stage}: {reason}", "WARN")
        return out

    # -- the episode ---------------------------------------------------------------------
    def next_fruit(self, remaining: list[Fruit]) -> Fruit:
        """The visit plan's next fruit; without one (order "nearest", the documented
        baseline), the fruit closest in the plane to the base."""
        if self.visit_plan is not None:
            left = {f.name: f for f in remaining}  # the plan's are at their sway's middle
            return next(left[f.name] for f in self.visit_plan.fruit if f.name in left)
        xy = self.exec.q()[:2]
        return min(remaining, key=lambda f: float(np.hypot(f.pos[0] - xy[0], f.pos[1] - xy[1])))

    def _to_pregrasp(self, stance: Stance, out: FruitOutcome) -> str:
        """The arm to the stance's pre-grasp; from the last drop, if the arm is still there
        (a shared stance), else from home. A drop with no path there goes home first (the
        stance's tests guarantee a path from home: a wide stance's on RETRY_EFFORT, and a
        path from home is asked for on that budget too, as the test had it; shelf 19000's
        orange_0_0_0 has one only there). The pre-grasp is taken at its 2 pi equivalents
        nearest where the arm is (`GuardedMotion.turned`)."""
        goal = stance.q_pregrasp[self.robot.arm_slice]
        reason = self.motion.move_arm(self.motion.turned(goal), out, None, "pregrasp")
        if reason and "planning failed" in reason and not self._at_home():
            self._event(f"{reason}; going home first", "WARN")
            reason = self.motion.move_arm(self.motion.home_here(), out, None, "home")
            if not reason:
                self.motion.arm_history.clear()
                reason = self.motion.move_arm(self.motion.turned(goal), out, None, "pregrasp")
        if reason and "planning failed" in reason and self._at_home():
            self._event(f"{reason}; planning again on {RETRY_EFFORT} x the budget", "WARN")
            reason = self.motion.move_arm(self.motion.turned(goal), out, None, "pregrasp",
                                          effort=RETRY_EFFORT)  # fmt: skip
        return reason

    def _folded_q(self) -> np.ndarray:
        """The robot's configuration with the arm at home: what the stance search plans the
        drive from (the arm folds during the drive, `_drive`), so that no fruit is called
        unreachable for a drive that folding first would allow."""
        q = self.exec.q().copy()
        q[self.robot.arm_slice] = self.planner.home
        return q

    def _next_from_here(self, fruit: Fruit) -> bool:
        """Whether the fruit picked next has a stance with the base where it stands (it is
        then kept for that pick, and the arm goes from the drop straight to its pre-grasp)."""
        rest = [f for f in self._remaining if f.name != fruit.name]
        if not rest or not self.shares:
            return False
        nxt = self.next_fruit(rest)
        if self.visit_plan is not None and not self.visit_plan.same_group(fruit.name, nxt.name):
            return False  # the plan drives to it (its arm is quicker from a stance of its own)
        stance = self.planner.stay_stance(
            self._at_sway_middle(nxt), self.exec.q(), self.others(), self.rng
        )  # fmt: skip
        if not isinstance(stance, Stance):
            return False
        self._pending = (nxt.name, stance)
        return True

    def _try(self, fruit: Fruit) -> FruitOutcome:
        """One pick of `fruit` (the arm brought home first, unless it waits at the last drop
        for this fruit's shared stance), then recovery if it failed."""
        waiting = self._pending is not None and self._pending[0] == fruit.name
        if not waiting:
            self._pending = None
        from_drop, self._from_drop = self._from_drop, False
        stuck = self.recover(None) if not (waiting or from_drop or self._at_home()) else ""
        if stuck:
            reason = f"not attempted: the arm could not get home ({stuck})"
            return FruitOutcome(fruit.name, not_attempted=True, stage="start", reason=reason)
        outcome = self.pick(fruit)
        self._previous = fruit.name
        if not outcome.picked and outcome.attempted:
            tally = self.contacts.attempt
            steps = tally.steps_in_contact
            self.recover(fruit)  # its contacts are this fruit's too (orchard 10717, sway 0.04)
            if tally.steps_in_contact > steps:
                outcome.add_contacts(tally.steps_in_contact - steps, tally.max_penetration_m,
                                     tally.touched)  # fmt: skip
        return outcome

    def run(self) -> list[FruitOutcome]:
        """Every fruit is tried in turn; no failure ends the episode. A fruit that fails before
        the cup holds it is tried once more after all the others (RETRY_STAGES). A fruit is
        recorded as `not_attempted` (never as unreachable) only when the arm cannot get home
        first."""
        remaining = [f for f in self.world.scene.fruit if f.ripe]
        if self.max_fruits is not None:
            remaining = sorted(remaining, key=lambda f: f.name)[: self.max_fruits]
        if self.recorder is not None:
            self.recorder.log_static()
            self.recorder.step(self.data)
        self._event(f"episode start: {len(remaining)} fruit to pick")
        if self.order not in UNPLANNED and remaining:
            self.visit_plan = plan_visits(
                self.planner, [self._at_sway_middle(f) for f in remaining], self.exec.q(),
                self.others(), self.order, self.seed,
            )  # fmt: skip
            p = self.visit_plan
            self._event(
                f"visit plan ({p.method}): {len(p.stances)} of {len(remaining)} fruit share their"
                f" stance with the next ({p.declined} shares declined for the arm's time),"
                f" estimated driving {p.drive_s:.1f} s (nearest-first "
                f"{p.nearest_drive_s:.1f} s), planned in {p.seconds:.1f} s"
            )
        retry: list[tuple[Fruit, FruitOutcome, int]] = []
        self._remaining = remaining
        while remaining:
            fruit = self.next_fruit(remaining)
            remaining.remove(fruit)
            outcome = self._try(fruit)
            if outcome.stage in RETRY_STAGES and not outcome.picked:
                retry.append((fruit, outcome, len(self.in_bin)))
                self._event(f"{fruit.name}: deferred, tried again after the others")
                continue
            self.outcomes.append(outcome)
        for fruit, first, picked_before in retry:
            if len(self.in_bin) == picked_before and first.stage == "stance":
                self.outcomes.append(first)  # nothing was picked since: no obstacle has gone
                continue
            outcome = self._try(fruit)
            outcome.tries = 2
            outcome.add_contacts_of(first)
            self.outcomes.append(outcome)
        self.contacts.new_attempt()
        self._still_in_bin()
        self._event("episode end")
        return self.outcomes
