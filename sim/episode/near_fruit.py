"""The picking episode's motions near the fruit: the approach (fast, then slow over the last
APPROACH_SLOW_M; re-aimed at a swaying fruit), the line the cup backs out along, and the
retreat along it. A mixin of `PickEpisode` (it uses the episode's world, executor, planner and
motions); split out of pick_episode.py by job, unchanged."""

from __future__ import annotations

import numpy as np

from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick.pick_planner import Payload
from picksim.planner.pick.stance import CONTACT_DEPTH_M, STANDOFF_M, Stance
from picksim.scenes.model import Fruit
from picksim.sim.episode.approach import (
    APPROACH_FAST_SPEED_MPS,
    APPROACH_SLOW_M,
    APPROACH_SPEED_MPS,
    CONTACT_TOLERANCE_M,
    RETREAT_SPEED_MPS,
    TRACK_TOLERANCE_M,
    contact_miss,
    line_duration,
)
from picksim.sim.episode.fruit_outcome import FruitOutcome

PULL_DISTANCE_M = 0.12


class NearFruitMotions:
    """The approach, pull line and retreat of `PickEpisode` (see the module docstring)."""

    def _approach(self, fruit: Fruit, stance: Stance, out: FruitOutcome) -> str:
        """The cup closes in on the fruit along a checked straight line from where the arm
        is (re-aimed, and re-checked, when a swaying fruit drifts)."""
        fruit_body = self.world.model.body(f"fruit/{fruit.name}").id
        axis, offset = stance.axis, fruit.radius - CONTACT_DEPTH_M
        q0 = self.exec.q()
        aim = self.data.xpos[fruit_body] - axis * offset
        line, why = self.planner.checked_line(q0, aim, axis, self.others(), fruit)
        if line is None:  # the base stopped a few mm off the stance: try the stance's own line
            arm = self.robot.arm_slice
            alt = np.tile(q0, (len(stance.approach), 1))
            alt[:, arm] = stance.approach[:, arm]
            checker = self.planner.arm_checker(q0, self.others(), fruit)
            ok = checker.edges_valid(alt[:-1, arm], alt[1:, arm], DEFAULT_EDGE_RESOLUTION_RAD)
            if not np.all(ok):
                return f"approach from the reached pre-grasp: {why}"
            line = alt
        if self.recorder is not None:
            self.recorder.planned_path(
                float(self.data.time), "approach", self.motion.tcp_points(line)
            )
        speed = APPROACH_SPEED_MPS

        def retarget(q_cmd: np.ndarray):
            nonlocal aim
            now = self.data.xpos[fruit_body] - axis * offset
            drift = float(np.linalg.norm(now - aim))
            if drift <= TRACK_TOLERANCE_M:
                return None
            new, why = self.planner.checked_line(q_cmd, now, axis, self.others(), fruit)
            if new is None:
                return f"re-aimed approach line: {why}"
            aim = now
            self._event(f"{fruit.name}: target moved {drift * 100:.1f} cm, re-aim")
            return new

        ends = self.motion.tcp_points(line[[0, -1]])
        distance = float(np.linalg.norm(ends[1] - ends[0]))
        follow = retarget if self.sway.active else None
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
                line, line_duration(distance - fast, speed), out, start=start, retarget=follow
            )
            if res is not None:
                slow.executed = np.vstack([res.executed, slow.executed])
            res = slow
        self.replans += res.replans
        out.replans = res.replans
        if res.stopped_by.startswith("contact"):
            self.motion.back_out(res.executed, f"approach: {res.stopped_by}", out)
            return f"approach: stopped, {res.stopped_by}"
        self.motion.arm_history.append(res.executed)
        if res.stopped_by:
            return f"approach: {res.stopped_by}"
        miss = contact_miss(self.exec, fruit_body, axis, offset)
        if miss > CONTACT_TOLERANCE_M:
            return f"cup missed the fruit by {miss * 100:.1f} cm"
        return ""

    def _pull_line(self, fruit: Fruit, stance: Stance) -> np.ndarray:
        """The checked line the cup backs out along (pull, then retreat): straight back along
        the axis; if that line does not pass, the approach the arm just executed, reversed."""
        q = self.exec.q()
        tcp = self.data.site_xpos[self.world.tcp_site].copy()
        back = max(PULL_DISTANCE_M, STANDOFF_M)
        line, _ = self.planner.checked_line(
            q, tcp - stance.axis * back, stance.axis, self.others(), fruit
        )
        if line is not None:
            return line
        came = self.motion.arm_history[-1][::-1]
        path = np.tile(self.exec.target, (len(came), 1))
        path[:, self.robot.arm_slice] = came
        return path

    def _retreat(
        self,
        fruit: Fruit,
        line: np.ndarray,
        progress: float,
        length_m: float,
        payload: Payload,
        out: FruitOutcome,
        always: bool = False,
    ) -> str:
        """When the fruit in the cup is too close to the tree for the drop motion to start
        (it came off its stem next to branches and leaves), or `always`, go on backing out
        along the checked pull line to the pre-grasp distance."""
        q = self.exec.q()
        checker = self.planner.arm_checker(q, self.others(), None, payload=payload)
        end = min(1.0, (STANDOFF_M + CONTACT_DEPTH_M) / max(length_m, 1e-9))
        if end <= progress or (not always and checker.valid(q[self.robot.arm_slice][None])[0]):
            return ""
        self._retreated = True
        back = (end - progress) * length_m
        self._event(f"{fruit.name}: retreat {back * 100:.1f} cm along the pull line")
        res = self.motion.follow_line(
            line, line_duration(back, RETREAT_SPEED_MPS), out, start=progress, end=end
        )
        if res.stopped_by:
            self.motion.back_out(res.executed, f"retreat: {res.stopped_by}", out)
            return f"retreat: stopped, {res.stopped_by}"
        self.motion.arm_history.append(res.executed)
        return ""
