"""The picking episode's drive to a stance, with the arm's motions blended into it where the
combined motion checks free (`blended_drive`). A mixin of `PickEpisode` (it uses the
episode's executor, planner and motions); split out of pick_episode.py by job, unchanged."""

from __future__ import annotations

import numpy as np

from picksim.planner.pick.base_path import SAME_POSE
from picksim.planner.pick.stance import Stance
from picksim.sim.episode.blended_drive import UNFOLD_OVERLAPS, Blend, blend, run_blend
from picksim.sim.episode.fruit_outcome import FruitOutcome


class DriveStage:
    """The base stage of `PickEpisode` (see the module docstring)."""

    def _drive(self, stance: Stance, out: FruitOutcome) -> str:
        """The base to the stance, the arm's motions blended into the drive where the combined
        motion checks free (`blended_drive`). From a drop, in turn: no fold at all, the arm
        driving in its drop pose (over the bin, inside the footprint) and going from there
        straight to the pre-grasp, with all of that alongside the drive (started later, it
        made drives slower than the usual fold and unfold do); the fold and the unfold; the
        fold alone (the unfold after the drive); else the fold before the drive. From home
        (or once folded): the unfold blended in, else the drive alone."""
        goal = stance.q_pregrasp[:3]
        q = self.exec.q()
        if np.max(np.abs(goal - q[:3])) < SAME_POSE:
            return ""
        pregrasp = stance.q_pregrasp[self.robot.arm_slice]
        if not self._at_home():  # the arm is where the last drop left it (`_try`)
            from_drop = (
                (pregrasp, q[self.robot.arm_slice], (1.0,), "way from the drop to the pre-grasp"),
                (pregrasp, None, UNFOLD_OVERLAPS, "fold, unfold"),
                (None, None, UNFOLD_OVERLAPS, "fold"),
            )
            for unfold, travel, overlaps, what in from_drop:
                planned = blend(self.motion, q, goal, unfold, travel, overlaps)
                if planned is not None:
                    return self._run_blend(planned, out, what)
            reason = self.motion.move_arm(self.motion.home_here(), out, None, "home")
            if reason:
                return reason
            self.motion.arm_history.clear()
            q = self.exec.q()
        planned = blend(self.motion, q, goal, pregrasp)
        if planned is not None:
            return self._run_blend(planned, out, "unfold")
        return self.motion.drive(goal, out)

    def _run_blend(self, planned: Blend, out: FruitOutcome, what: str) -> str:
        self._event(f"{out.name}: drive of {planned.trajectory.duration:.1f} s with the"
                    f" arm's {what} blended in")  # fmt: skip
        reason = run_blend(self.motion, planned, out)
        self._at_pregrasp = not reason and planned.unfold is not None
        return reason
