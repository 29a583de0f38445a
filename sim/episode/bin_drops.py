"""The picking episode's drop: the held fruit carried over the bin, released, watched until
it is in, and the final verdict on where every picked fruit lies. A mixin of `PickEpisode`
(it uses the episode's world, executor, planner and motions); split out of pick_episode.py
by job, unchanged."""

from __future__ import annotations

from collections.abc import Callable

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


class BinDrops:
    """The drop, release and bin verdict of `PickEpisode` (see the module docstring)."""

    def _to_drop(
        self, fruit: Fruit, payload: Payload, out: FruitOutcome, back_off: Callable[[], str]
    ) -> str:
        """The held fruit to over the bin. Where the planner finds no arm path to the drop
        configuration (it spent its whole budget), another one is chosen (DROP_TRIES in all);
        if none is reachable from where the pull left the arm, the arm backs out along the pull
        line to the pre-grasp distance (`back_off`: the way the cup came in), carries the fruit
        home and tries again from there, planning on RETRY_EFFORT x the usual budget. "" when
        it got there."""
        reason, tried = "", []
        for stage, effort in (("drop", 1), ("drop from home", RETRY_EFFORT)):
            if stage != "drop":
                self._event(f"{fruit.name}: {reason}; carrying the fruit home first", "WARN")
                backed = back_off()
                if backed:
                    return f"{reason}; then {backed}"
                home = self.motion.move_arm(self.planner.home, out, None, "home with the fruit",
                                            payload, effort)  # fmt: skip
                if home:
                    return f"{reason}; then {home}"
            for _ in range(DROP_TRIES):
                drop = self.planner.drop_configuration(
                    self.exec.q(), self.others(), fruit, self.rng, payload,
                    bin_contents(self.world, self.data, self.in_bin), tried,
                )  # fmt: skip
                if drop is None:
                    if not tried:
                        self.ik_failures += 1
                        return "no collision-free IK solution over the bin"
                    break
                tried.append(drop)
                reason = self.motion.move_arm(drop, out, None, stage, payload, effort)
                if "arm planning failed" not in reason:
                    return reason
        return reason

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
        eq = self.world.model.equality(f"suction/{fruit.name}").id
        if self.data.eq_active[eq]:
            self.data.eq_active[eq] = 0
            self._event(f"{fruit.name}: suction off")
