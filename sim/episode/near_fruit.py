"""The picking episode's approach to a fruit: a checked line, fast and then slow over the
last APPROACH_SLOW_M, re-aimed at a swaying fruit for REAIM_WINDOW_S at most, and closed in on
again where the cup ends off it (APPROACH_CHASES). A mixin of `PickEpisode` (it uses the
episode's world, executor, planner and motions); the way back with the fruit is `way_back.py`."""

from __future__ import annotations

import numpy as np

from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick.stance import CONTACT_DEPTH_M, Stance
from picksim.scenes.model import Fruit
from picksim.sim.episode.approach import (
    APPROACH_FAST_SPEED_MPS,
    APPROACH_SLOW_M,
    APPROACH_SPEED_MPS,
    CONTACT_TOLERANCE_M,
    TRACK_TOLERANCE_M,
    contact_miss,
    contact_point,
    line_duration,
)
from picksim.sim.episode.fruit_outcome import FruitOutcome
from picksim.sim.episode.guarded_motion import backs_out

APPROACH_CHASES = 2
"""A swaying fruit the cup missed at the end of its approach line is closed in on again, along
a new checked line to where it is then, at most this many times..."""
CHASE_WAIT_S = 2.0
"""...and where no such line passes (the fruit swung out of reach, or behind a leaf), the cup
holds still and tries again every CHASE_POLL_S, for at most this long in all (a sway period is
1.7-3.3 s: `sway.FREQUENCY_RANGE_HZ`)."""
CHASE_POLL_S = 0.1
REAIM_WINDOW_S = 3.0
"""An approach line is re-aimed at a swaying fruit for this long at most, then run out as it
is (the cup closes in again at its end, APPROACH_CHASES): a fruit that moves faster than the
cup closes in (APPROACH_SPEED_MPS) had the line re-aimed at every control period, each new
line followed over the time left, and the cup never arrived (trellis 22702 at sway 0.08,
tomato_1_6: 100 s of simulated time and 1700 re-aims, and counting). A sway period is
1.7-3.3 s; at sway 0.04 no approach re-aimed more than 13 times."""


class NearFruitMotions:
    """The approach of `PickEpisode` to a fruit (see the module docstring)."""

    def _approach(self, fruit: Fruit, stance: Stance, out: FruitOutcome) -> str:
        """The cup closes in on the fruit along a checked straight line from where the arm
        is (re-aimed, and re-checked, when a swaying fruit drifts)."""
        fruit_body = self.world.model.body(f"fruit/{fruit.name}").id
        axis, offset = stance.axis, fruit.radius - CONTACT_DEPTH_M
        q0 = self.exec.q()
        aim = contact_point(self.exec, fruit_body, axis, offset)
        line, why = self.planner.checked_line(q0, aim, axis, self.others(), fruit)
        if line is None:  # the base stopped a few mm off the stance: try the stance's own line
            arm = self.robot.arm_slice
            alt = np.tile(q0, (len(stance.approach), 1))  # turned as the arm reached it
            turns = self.motion.turned(stance.q_pregrasp[arm]) - stance.q_pregrasp[arm]
            alt[:, arm] = stance.approach[:, arm] + turns
            checker = self.planner.arm_checker(q0, self.others(), fruit)
            ok = checker.edges_valid(alt[:-1, arm], alt[1:, arm], DEFAULT_EDGE_RESOLUTION_RAD)
            if not np.all(ok):
                return f"approach from the reached pre-grasp: {why}"
            line = alt
        if self.recorder is not None:
            self.recorder.planned_path(
                float(self.data.time), "approach", self.motion.tcp_points(line)
            )
        ends = self.motion.tcp_points(line[[0, -1]])
        distance = float(np.linalg.norm(ends[1] - ends[0]))
        follow = self._follower(fruit, axis, offset, aim) if self.sway.active else None
        fast = max(distance - APPROACH_SLOW_M, 0.0)
        res = None
        if fast > 0.0:  # most of the way fast, to APPROACH_SLOW_M short (a swaying fruit is
            # re-aimed in the slow part, which starts from wherever this one ends)
            res = self.motion.follow_line(
                line, line_duration(fast, APPROACH_FAST_SPEED_MPS), out, end=fast / distance,
                settle_s=0.0,
            )  # fmt: skip
        if res is None or res.completed:
            start = res.progress if res is not None else 0.0
            slow = self.motion.follow_line(
                line, line_duration(distance - fast, APPROACH_SPEED_MPS), out, start=start,
                retarget=follow,
            )  # fmt: skip
            if res is not None:
                slow.executed = np.vstack([res.executed, slow.executed])
            res = slow
        reason = self._approach_ended(res, out)
        if reason:
            return reason
        return self._close_in(fruit, fruit_body, axis, offset, out)

    def _close_in(self, fruit: Fruit, fruit_body: int, axis: np.ndarray, offset: float,
                  out: FruitOutcome) -> str:  # fmt: skip
        """Where the approach line ended with the cup off a swaying fruit, close in again
        along a new checked line to where it is then (APPROACH_CHASES times at most), the cup
        holding still while no line passes (CHASE_WAIT_S); "" once the cup is on the fruit."""
        miss = contact_miss(self.exec, fruit_body, axis, offset)
        chases, waited = 0, 0.0
        while miss > CONTACT_TOLERANCE_M and self.sway.active and chases < APPROACH_CHASES:
            q = self.exec.q()
            aim = contact_point(self.exec, fruit_body, axis, offset)
            line, why = self.planner.checked_line(q, aim, axis, self.others(), fruit)
            if line is None:  # out of reach or blocked now: it swings back within a period
                if waited >= CHASE_WAIT_S:
                    return (f"cup missed the fruit by {miss * 100:.1f} cm; no line to close"
                            f" in again within {waited:.1f} s ({why})")  # fmt: skip
                res = self.motion.follow_line(np.vstack([q, q]), CHASE_POLL_S, out, settle_s=0.0)
                waited += CHASE_POLL_S
            else:
                chases += 1
                self._event(f"{fruit.name}: cup missed by {miss * 100:.1f} cm, closing in again")
                res = self.motion.follow_line(
                    line, line_duration(miss, APPROACH_SPEED_MPS), out,
                    retarget=self._follower(fruit, axis, offset, aim),
                )  # fmt: skip
            reason = self._approach_ended(res, out, more=True)
            if reason:
                return reason
            miss = contact_miss(self.exec, fruit_body, axis, offset)
        if miss > CONTACT_TOLERANCE_M:
            again = f" (closed in again {chases} times)" if chases else ""
            return f"cup missed the fruit by {miss * 100:.1f} cm{again}"
        return ""

    def _approach_ended(self, res, out: FruitOutcome, more: bool = False) -> str:
        """Book an approach motion's end: its re-aims, its samples (`more`: a hold or a
        closing-in after the first line, joined to it: the approach stays one motion, the
        way the pull line may come back), and a contact (backed out of) or another stop as
        the reason the approach ends there ("" when it completed)."""
        self.replans += res.replans
        out.replans += res.replans
        if backs_out(res.stopped_by):
            self.motion.back_out(res.executed, f"approach: {res.stopped_by}", out)
            return f"approach: stopped, {res.stopped_by}"
        history = self.motion.arm_history
        if more and history:
            history[-1] = np.vstack([history[-1], res.executed])
        else:
            history.append(res.executed)
        if res.stopped_by:
            return f"approach: {res.stopped_by}"
        return ""

    def _follower(self, fruit: Fruit, axis: np.ndarray, offset: float, aim: np.ndarray):
        """The re-aiming of an approach to a swaying fruit (`follow_path`'s retarget): when
        the fruit's contact point has drifted more than TRACK_TOLERANCE_M from where the line
        ends, a checked line from the commanded pose to where it is now. Where that line does
        not pass, the line being followed is kept (it was checked; the cup closes in again
        at its end, APPROACH_CHASES); for REAIM_WINDOW_S at most."""
        fruit_body = self.world.model.body(f"fruit/{fruit.name}").id
        aimed = [np.asarray(aim, dtype=float)]
        since, told = float(self.data.time), [False]  # told: the run-out said once

        def retarget(q_cmd: np.ndarray):
            now = contact_point(self.exec, fruit_body, axis, offset)
            drift = float(np.linalg.norm(now - aimed[0]))
            if drift <= TRACK_TOLERANCE_M:
                return None
            if float(self.data.time) - since > REAIM_WINDOW_S:  # the line is run out
                if not told[0]:
                    told[0] = True
                    self._event(
                        f"{fruit.name}: target moved {drift * 100:.1f} cm after"
                        f" {REAIM_WINDOW_S:.0f} s of re-aiming; the line is kept"
                    )
                return None
            aimed[0] = now  # where a new line was tried (not tried again until it drifts)
            new, why = self.planner.checked_line(q_cmd, now, axis, self.others(), fruit)
            if new is None:
                self._event(f"{fruit.name}: target moved {drift * 100:.1f} cm; the re-aimed"
                            f" line does not pass ({why}), the line is kept")  # fmt: skip
                return None
            self._event(f"{fruit.name}: target moved {drift * 100:.1f} cm, re-aim")
            return new

        return retarget
