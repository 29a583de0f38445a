"""The picking episode: for each fruit, plan and execute stance, base drive, arm approach,
suction, pull until the stem gives way, retreat, drop in the bin, and arm home.

A failure at any stage is recorded for that fruit with its reason and the episode moves on to
the next fruit. MuJoCo is the judge: robot contacts with anything but the target fruit make the
pick a failure, and a fruit counts as picked only when its body ends inside the bin's volume.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from planner.path import path_length
from planner.pick.pick_planner import Payload, PickPlanner
from planner.pick.stance import CONTACT_DEPTH_M, STANDOFF_M, Stance, StanceFailure
from planner.timing import Trajectory, time_parametrize
from robots import parts
from scenes.model import Fruit
from sim.approach import approach as track_approach
from sim.approach import pull as track_pull
from sim.approach import retreat as track_retreat
from sim.contact_monitor import ContactMonitor
from sim.equality import activate_weld_here
from sim.executor import Executor
from sim.recording import EpisodeRecorder
from sim.stem_monitor import StemMonitor
from sim.sway import SwayDriver
from sim.world import World

PULL_DISTANCE_M = 0.12
LINE_SPEED_SCALE = 0.15
"""Cartesian approach and pull run at this fraction of the joint limits."""
FREE_SPEED_SCALE = 0.6
RELEASE_WAIT_S = 0.6


@dataclass
class FruitOutcome:
    name: str
    picked: bool = False
    reachable: bool = False
    attempted: bool = False
    stage: str = ""
    reason: str = ""
    contacts: int = 0
    max_penetration_m: float = 0.0
    touched: list[str] = field(default_factory=list)
    replans: int = 0
    peak_stem_force_n: float = 0.0
    detach_force_n: float = 0.0
    cycle_time_s: float = 0.0
    arm_time_s: float = 0.0
    joint_path_rad: float = 0.0
    tcp_path_m: float = 0.0


class PickEpisode:
    def __init__(
        self,
        world: World,
        planner: str,
        seed: int,
        recorder: EpisodeRecorder | None,
        max_fruits: int | None = None,
        sway_m: float = 0.0,
    ) -> None:
        self.world = world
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
        self.planner = PickPlanner(self.robot, world.scene, planner, seed)
        self.in_bin: set[str] = set()
        self.held: str | None = None
        self.outcomes: list[FruitOutcome] = []
        self.ik_failures = 0
        self.tracking_error_max = 0.0
        self.replans = 0

    # -- helpers -------------------------------------------------------------------------
    def others(self) -> list[Fruit]:
        """Every fruit that is an obstacle now, where MuJoCo has it now (hanging, swaying, or
        fallen after a failed pick); not the fruit in the bin or in the cup."""
        out = []
        for f in self.world.scene.fruit:
            if f.name in self.in_bin or f.name == self.held:
                continue
            body = self.world.model.body(f"fruit/{f.name}").id
            out.append(dataclasses.replace(f, pos=tuple(float(x) for x in self.data.xpos[body])))
        return out

    def _event(self, text: str, level: str = "INFO") -> None:
        if self.recorder is not None:
            self.recorder.event(float(self.data.time), text, level)

    def _tcp_points(self, qs: np.ndarray) -> np.ndarray:
        data = self.robot.model.createData()
        return np.array([self.robot.tcp_pose(q, data).translation for q in qs])

    def _run(self, traj: Trajectory, joints: np.ndarray):
        res = self.exec.follow(traj, joints)
        self.tracking_error_max = max(self.tracking_error_max, res.tracking_error_max)
        return res

    def _arm_traj(self, path: np.ndarray, scale: float, checker=None) -> Trajectory:
        arm = self.robot.arm_slice
        lim = self.robot.limits
        return time_parametrize(
            path, lim.velocity[arm] * scale, lim.acceleration[arm] * scale, checker=checker
        )

    def _payload(self, fruit: Fruit) -> Payload:
        """The fruit in the cup as the suction weld holds it (centre in the tool frame)."""
        eq = self.world.model.equality(f"suction/{fruit.name}").id
        center = self.world.model.eq_data[eq, 3:6]
        return Payload(tuple(float(x) for x in center), fruit.radius)

    def _move_arm(
        self,
        goal: np.ndarray,
        outcome: FruitOutcome,
        target: Fruit | None,
        stage: str,
        payload: Payload | None = None,
    ) -> str:
        q = self.exec.q()
        plan = self.planner.arm_path(q, goal, self.others(), target, payload)
        t = float(self.data.time)
        if self.recorder is not None:
            self.recorder.scalar(t, f"plots/planning_s/{stage}", plan.stats.total_seconds)
        if not plan.solved:
            return f"{stage}: arm planning failed ({plan.status.value}: {plan.reason})"
        full = np.tile(q, (len(plan.waypoints), 1))
        full[:, self.robot.arm_slice] = plan.waypoints
        if self.recorder is not None:
            self.recorder.planned_path(t, stage, self._tcp_points(full))
        outcome.joint_path_rad += path_length(plan.waypoints)
        self._event(
            f"{stage}: arm path of {len(plan.waypoints)} waypoints, "
            f"{path_length(plan.waypoints):.2f} rad, planned in "
            f"{plan.stats.total_seconds * 1e3:.0f} ms"
        )
        checker = self.planner.arm_checker(q, self.others(), target, payload=payload)
        traj = self._arm_traj(plan.waypoints, FREE_SPEED_SCALE, checker)
        arm = np.arange(self.robot.nq)[self.robot.arm_slice]
        res = self._run(traj, arm)
        outcome.arm_time_s += res.duration_s
        return ""

    # -- one pick ------------------------------------------------------------------------
    def _drive(self, base_goal: np.ndarray, outcome: FruitOutcome) -> str:
        q = self.exec.q()
        plan = self.planner.base_path(q, base_goal, self.others())
        if self.recorder is not None:
            self.recorder.scalar(
                float(self.data.time), "plots/planning_s/base", plan.stats.total_seconds
            )
        if not plan.solved:
            return f"base planning failed ({plan.status.value}: {plan.reason})"
        lim = self.robot.limits
        base = self.robot.base_slice
        checker = self.planner.whole_body_checker(self.others(), None)
        full = np.tile(q, (len(plan.waypoints), 1))
        full[:, base] = plan.waypoints
        traj = time_parametrize(
            full,
            np.r_[lim.velocity[base], np.full(6, 1e3)],
            np.r_[lim.acceleration[base], np.full(6, 1e3)],
            checker=checker,
        )
        traj = Trajectory(
            traj.times, traj.positions[:, base], traj.velocities[:, base], traj.method
        )
        self._event(f"base: path of {len(plan.waypoints)} waypoints, {traj.duration:.1f} s")
        if self.recorder is not None:
            pts = np.column_stack([plan.waypoints[:, :2], np.full(len(plan.waypoints), 0.05)])
            self.recorder.planned_path(float(self.data.time), "base", pts)
        self._run(traj, np.arange(3))
        return ""

    def pick(self, fruit: Fruit) -> FruitOutcome:
        out = FruitOutcome(fruit.name, detach_force_n=fruit.detach_force_n)
        t_start = float(self.data.time)
        self.contacts.new_attempt()
        fruit_geom = self.world.model.geom(f"fruit/{fruit.name}").id
        self.contacts.allow(set())
        out.stage = "stance"
        stance = self.planner.stance(fruit, self.exec.q(), self.others(), self.rng)
        if isinstance(stance, StanceFailure):
            self.ik_failures += stance.ik_failures
            out.reason = f"unreachable: {stance.reason} ({stance.candidates_tried} stances tried)"
            self._event(f"{fruit.name}: {out.reason}", "WARN")
            return out
        assert isinstance(stance, Stance)
        out.reachable = out.attempted = True
        self._event(f"{fruit.name}: stance at base {np.round(stance.q_pregrasp[:3], 2).tolist()}")
        stages = (
            ("base", lambda: self._drive(stance.q_pregrasp[:3], out)),
            (
                "pregrasp",
                lambda: self._move_arm(
                    stance.q_pregrasp[self.robot.arm_slice], out, fruit, "pregrasp"
                ),
            ),
        )
        for name, stage in stages:
            out.stage = name
            reason = stage()
            if reason:
                return self._fail(out, reason)
        out.stage = "approach"
        self.contacts.allow({fruit_geom})
        if self.recorder is not None:
            pts = self._tcp_points(stance.approach)
            self.recorder.planned_path(float(self.data.time), "approach", pts)
        fruit_body = self.world.model.body(f"fruit/{fruit.name}").id
        approach = track_approach(
            self.exec,
            self.planner.ik,
            fruit_body,
            fruit.radius,
            stance.axis,
            STANDOFF_M,
            CONTACT_DEPTH_M,
            on_replan=lambda d: self._event(f"{fruit.name}: target moved {d * 100:.1f} cm, re-aim"),
        )
        self.replans += approach.replans
        out.replans = approach.replans
        out.arm_time_s += approach.duration_s
        if not approach.reached:
            return self._fail(out, f"cup missed the fruit by {approach.miss_m * 100:.1f} cm")
        activate_weld_here(
            self.world.model, self.data, self.world.model.equality(f"suction/{fruit.name}").id
        )
        self._event(f"{fruit.name}: suction on")
        out.stage = "pull"
        self.stems.watch(fruit)
        pulled = track_pull(
            self.exec,
            self.planner.ik,
            stance.axis,
            PULL_DISTANCE_M,
            stop=lambda: "detached" if self.stems.detached_at else "",
        )
        out.arm_time_s += pulled.duration_s
        out.peak_stem_force_n = self.stems.peak_force_n
        if self.stems.detached_at is None:
            self._release(fruit)
            return self._fail(
                out,
                f"stem held: peak pull {self.stems.peak_force_n:.1f} N "
                f"< detachment force {fruit.detach_force_n:.1f} N",
            )
        self._event(f"{fruit.name}: stem gave way at {self.stems.peak_force_n:.1f} N")
        self.held = fruit.name
        payload = self._payload(fruit)
        out.stage = "retreat"
        out.arm_time_s += self._retreat(fruit, stance, pulled.miss_m, payload)
        out.stage = "drop"
        drop = self.planner.drop_configuration(
            self.exec.q(), self.others(), fruit, self.rng, payload
        )
        if drop is None:  # recover() lets go of the fruit and waits for it to fall
            self.ik_failures += 1
            return self._fail(out, "no collision-free IK solution over the bin")
        reason = self._move_arm(drop, out, None, "drop", payload)
        if reason:
            return self._fail(out, reason)
        self._release(fruit)
        self.exec.hold(RELEASE_WAIT_S)
        inside = self._in_bin(fruit)
        if inside:
            self.contacts.add_payload(fruit_geom)
            self.in_bin.add(fruit.name)
        if not inside:
            body = self.world.model.body(f"fruit/{fruit.name}").id
            self._event(f"{fruit.name}: released at {np.round(self.data.xpos[body], 3).tolist()}")
        self.contacts.allow(set())
        out.stage = "home"
        reason = self._move_arm(self.planner.home, out, None, "home")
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

    def recover(self, fruit: Fruit) -> bool:
        """After a failed pick: suction off, arm back home. False when the arm cannot get home
        (the episode then stops: driving with the arm out is not safe)."""
        if self.held == fruit.name:
            self._release(fruit)
            self.exec.hold(RELEASE_WAIT_S)  # let a dropped fruit fall before it is an obstacle
        arm = self.exec.q()[self.robot.arm_slice]
        if np.max(np.abs(arm - self.planner.home)) < 1e-2:
            return True
        scratch = FruitOutcome(fruit.name)
        reason = self._move_arm(self.planner.home, scratch, None, "recover")
        if reason:
            self._event(f"cannot bring the arm home: {reason}", "ERROR")
            return False
        return True

    def _retreat(self, fruit: Fruit, stance: Stance, pulled_m: float, payload: Payload) -> float:
        """When the fruit in the cup is too close to the tree for the drop motion to start
        (it came off its stem next to branches and leaves), back out along the approach line,
        which was checked free, to the pre-grasp distance. Returns the time it took."""
        q = self.exec.q()
        arm = q[self.robot.arm_slice]
        checker = self.planner.arm_checker(q, self.others(), None, payload=payload)
        back = STANDOFF_M + CONTACT_DEPTH_M - pulled_m
        if back <= 0 or checker.valid(arm[None])[0]:
            return 0.0
        self._event(f"{fruit.name}: retreat {back * 100:.1f} cm along the approach line")
        return track_retreat(self.exec, self.planner.ik, stance.axis, back).duration_s

    def _release(self, fruit: Fruit) -> None:
        self.held = None
        eq = self.world.model.equality(f"suction/{fruit.name}").id
        if self.data.eq_active[eq]:
            self.data.eq_active[eq] = 0
            self._event(f"{fruit.name}: suction off")

    def _in_bin(self, fruit: Fruit) -> bool:
        center, half = parts.bin_inner_box()
        body = self.world.model.body(f"fruit/{fruit.name}").id
        base = self.world.model.body("mobile_base").id
        rot = self.data.xmat[base].reshape(3, 3)
        local = rot.T @ (self.data.xpos[body] - self.data.xpos[base])
        return bool(np.all(np.abs(local - np.array(center)) <= np.array(half) + 1e-3))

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
        """Nearest-first (the documented baseline): closest in the plane to the base."""
        xy = self.exec.q()[:2]
        return min(remaining, key=lambda f: float(np.hypot(f.pos[0] - xy[0], f.pos[1] - xy[1])))

    def run(self) -> list[FruitOutcome]:
        remaining = [f for f in self.world.scene.fruit if f.ripe]
        if self.max_fruits is not None:
            remaining = sorted(remaining, key=lambda f: f.name)[: self.max_fruits]
        if self.recorder is not None:
            self.recorder.log_static()
            self.recorder.step(self.data)
        self._event(f"episode start: {len(remaining)} fruit to pick")
        while remaining:
            fruit = self.next_fruit(remaining)
            remaining.remove(fruit)
            outcome = self.pick(fruit)
            self.outcomes.append(outcome)
            if not outcome.picked and outcome.attempted and not self.recover(fruit):
                for f in remaining:
                    self.outcomes.append(
                        FruitOutcome(f.name, stage="stance", reason="not tried: arm stuck")
                    )
                break
        self.contacts.new_attempt()
        self._event("episode end")
        return self.outcomes
