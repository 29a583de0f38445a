"""The picking episode's drop: the held fruit carried over the bin, released, watched until
it is in, and the final verdict on where every picked fruit lies. A mixin of `PickEpisode`
(it uses the episode's world, executor, planner and motions); split out of pick_episode.py
by job, unchanged."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from picksim.planner.pick.pick_planner import RETRY_EFFORT, Payload
from picksim.scenes.model import Fruit
from picksim.sim.episode.fruit_outcome import FruitOutcome, bin_contents, in_bin

RELEASE_WAIT_S = 0.6
"""The longest the arm waits over the bin for a released fruit to fall in."""
FALL_CHECK_S = 0.02
"""A released fruit found inside the bin's volume at two such checks in a row has fallen in:
the arm moves on (it used to wait RELEASE_WAIT_S every time). Where it comes to rest is
judged at the end of the episode (`_still_in_bin`)."""
DROP_TRIES = 2
"""Drop configurations tried from each start (where the pull ended, then home)."""
DROP_BASES_TRIED = 4
"""Base poses a drop elsewhere tests in full (drop configuration and the arm's path to it
planned there) before it gives up; the cheap whole-body test at the pose comes first."""
DROP_RING_M = (0.5, 1.0, 1.5)
"""Distances of the candidate base poses around the stance for a drop elsewhere..."""
DROP_RING_DIRECTIONS = 8
"""...in this many directions, at the stance's heading and the opposite one."""


NO_DROP_HERE = "no collision-free IK solution over the bin"
"""Why a drop failed where no drop configuration was found (`drop_configuration`)."""


class BinDrops:
    """The drop, release and bin verdict of `PickEpisode` (see the module docstring)."""

    def _to_drop(
        self, fruit: Fruit, payload: Payload, out: FruitOutcome, back_off: Callable[[], str]
    ) -> str:
        """The held fruit to over the bin. Where the planner finds no arm path to the drop
        configuration (it spent its whole budget), another one is chosen (DROP_TRIES in all);
        if none is reachable from where the pull left the arm (or there is no drop
        configuration over the bin at all), the arm backs out along the pull line to the
        pre-grasp distance (`back_off`: the way the cup came in), carries the fruit home and
        tries again from there, planning on RETRY_EFFORT x the usual budget (from where it backed
        out to, if it found no way home); and if that fails too, the base carries the fruit to
        where a drop is (`_drop_elsewhere`). "" when it got there."""
        reason, tried = "", []
        for stage, effort in (("drop", 1), ("drop from home", RETRY_EFFORT)):
            if stage != "drop":
                self._event(f"{fruit.name}: {reason}; carrying the fruit home first", "WARN")
                backed = back_off()
                if backed:
                    return f"{reason}; then {backed}"
                home = self.motion.move_arm(self.motion.home_here(), out, None,
                                            "home with the fruit", payload, effort)  # fmt: skip
                if home:  # (the fruit at home can be in the way: orchard 10725, sway 0.04)
                    self._event(f"{fruit.name}: {home}; the drop is planned from here", "WARN")
                    stage = "drop from the way back"
                    tried.clear()  # from here, on RETRY_EFFORT, the first ones may do
            for _ in range(DROP_TRIES):
                drop = self.planner.drop_configuration(
                    self.exec.q(), self.others(), fruit, self.rng, payload,
                    bin_contents(self.world, self.data, self.in_bin), tried,
                )  # fmt: skip
                if drop is None:
                    if not tried:
                        reason = f"{stage}: {NO_DROP_HERE}"
                    break
                tried.append(drop)
                reason = self.motion.move_arm(drop, out, None, stage, payload, effort)
                if not reason:
                    self._drop_bases.append(self.exec.q()[:3].copy())
                if "arm planning failed" not in reason:
                    return reason
        reason = self._drop_elsewhere(fruit, payload, out, reason)
        if NO_DROP_HERE in reason:
            self.ik_failures += 1
        return reason

    def _drop_elsewhere(self, fruit: Fruit, payload: Payload, out: FruitOutcome,
                        reason: str) -> str:  # fmt: skip
        """No drop is reachable from home where the base stands (a low branch over the bin:
        orchard seed 8949's apple_0_3_1, where the lattice and RRT-Connect both used their
        whole budget): the base carries the fruit, arm at home, to a pose where one is. The
        candidates (`_drop_bases_near`) are tested before the base moves: the whole body with
        the fruit free there, a drop configuration found, the drive and the arm's path to the
        drop planned; the drive is planned, timed and checked with the fruit in the cup. ""
        when the arm got there, else why not (`reason` when no pose would do)."""
        others = self.others()
        contents = bin_contents(self.world, self.data, self.in_bin)
        tested = 0
        for base in self._drop_bases_near(payload, others):
            if tested == DROP_BASES_TRIED:
                break
            q = self.exec.q().copy()
            q[:3] = base
            drop = self.planner.drop_configuration(q, others, fruit, self.rng, payload,
                                                   contents)  # fmt: skip
            tested += 1
            if (
                drop is None
                or not self.planner.base_path(self.exec.q(), base, others, payload).solved
                or not self.planner.arm_path(q, drop, others, None, payload).solved
            ):
                continue
            self._event(f"{fruit.name}: {reason}; carrying the fruit to a drop at base "
                        f"{np.round(base, 2).tolist()}", "WARN")  # fmt: skip
            moved = self.motion.drive(base, out, payload)
            if moved:
                return f"{reason}; then {moved}"
            got = self.motion.move_arm(drop, out, None, "drop elsewhere", payload)
            if not got:
                self._drop_bases.append(self.exec.q()[:3].copy())
                return ""
            if "arm planning failed" not in got:
                return f"{reason}; then {got}"
        return reason

    def _drop_bases_near(self, payload: Payload, others: list[Fruit]) -> list[np.ndarray]:
        """Candidate base poses for a drop elsewhere, nearest first (distance in the plane,
        then turn): where this episode's drops were made, where it started, and a ring around
        the stance (DROP_RING_M x DROP_RING_DIRECTIONS, each at the stance's heading and the
        opposite one); only those where the robot, arm at home with the fruit in the cup, is
        free."""
        q = self.exec.q()
        poses = [*self._drop_bases]
        for r in DROP_RING_M:
            for a in np.arange(DROP_RING_DIRECTIONS) * (2 * np.pi / DROP_RING_DIRECTIONS):
                for yaw in (q[2], q[2] + np.pi):
                    poses.append(np.array([q[0] + r * np.cos(a), q[1] + r * np.sin(a), yaw]))
        for yaw in (q[2] + np.pi / 2, q[2] - np.pi / 2, q[2] + np.pi):
            poses.append(np.array([q[0], q[1], yaw]))
        poses = [np.array([p[0], p[1], np.angle(np.exp(1j * p[2]))]) for p in poses]
        full = np.tile(q, (len(poses), 1))
        full[:, :3] = poses
        free = self.planner.whole_body_checker(others, None, payload).valid(full)

        def cost(p: np.ndarray) -> tuple[float, float]:
            turn = abs(float(np.angle(np.exp(1j * (p[2] - q[2])))))
            return round(float(np.hypot(p[0] - q[0], p[1] - q[1])), 6), round(turn, 6)

        return sorted((p for p, ok in zip(poses, free, strict=True) if ok), key=cost)

    def _let_fall(self, fruit: Fruit) -> bool:
        """Hold the arm while the released fruit falls, until it is in the bin (see
        FALL_CHECK_S) or RELEASE_WAIT_S has passed; whether it is in the bin then."""
        inside, waited = 0, 0.0
        while waited < RELEASE_WAIT_S - 1e-9 and inside < 2:
            self.exec.hold(FALL_CHECK_S)
            waited += FALL_CHECK_S
            inside = inside + 1 if in_bin(self.world, self.data, fruit.name) else 0
        return in_bin(self.world, self.data, fruit.name)

    def _still_in_bin(self) -> None:
        """The final verdict: a fruit counted picked that has since left the bin (bounced
        out, knocked out) is not picked."""
        for out in self.outcomes:
            if out.picked and not in_bin(self.world, self.data, out.name):
                out.picked, out.stage = False, "drop"
                out.reason = "fell out of the bin after it was released"
                self.in_bin.discard(out.name)
                self._event(f"{out.name}: {out.reason}", "WARN")

    def _release(self, fruit: Fruit) -> None:
        self.held = None
        self.contacts.hold(None)
        eq = self.world.model.equality(f"suction/{fruit.name}").id
        if self.data.eq_active[eq]:
            self.data.eq_active[eq] = 0
            self._event(f"{fruit.name}: suction off")
