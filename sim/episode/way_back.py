"""The picking episode's way back with the fruit in the cup: the pull line, the retreat along
it, and where that would bring the held fruit too close to the tree or into a swaying
neighbour, shorter lines, escape lines and a step aside (`WayBackMotions._ways_back`), timed
against where the swaying fruit are predicted to be. A mixin of `PickEpisode`; split out of
near_fruit.py by job, unchanged."""

from __future__ import annotations

from collections.abc import Iterator
from typing import NamedTuple

import numpy as np

from picksim.planner.collision.environment import points_clearance
from picksim.planner.pick.pick_planner import Payload
from picksim.planner.pick.stance import CONTACT_DEPTH_M, STANDOFF_M, Stance
from picksim.scenes.model import Fruit
from picksim.sim.episode.approach import (
    APPROACH_FAST_SPEED_MPS,
    CONTROL_PERIOD_S,
    RETREAT_SPEED_MPS,
    line_duration,
    motion_samples,
    path_samples,
)
from picksim.sim.episode.fruit_outcome import FruitOutcome
from picksim.sim.episode.near_fruit import CHASE_POLL_S

PULL_DISTANCE_M = 0.12
RETREAT_SAMPLES = 16
"""Configurations of the retreat checked with the held fruit (and their midpoints)."""
RETREAT_WAIT_S = 1.0
"""Where no way back keeps the fruit just taken clear (`_way_back`), the arm holds still and
looks again every CHASE_POLL_S, for at most this long: the arm and the fruit in the cup are
still settling from the stem's release. Orchard 10704, sway 0.04, apple_0_0_0: no way back at
once (the fruit 3.3 cm from the tree), an escape line 0.1 s later."""
RETREAT_SPEEDS_MPS = (RETREAT_SPEED_MPS, APPROACH_FAST_SPEED_MPS)
"""Speeds a way back is tried at: the faster one leaves a swaying neighbour's reach sooner."""
SWAY_PASS_MARGIN_M = 0.005
SWAY_DRIFT_MPS = 0.01
"""How far the held fruit must keep from where a swaying fruit is predicted to be
(`SwayDriver.ahead`): SWAY_PASS_MARGIN_M, plus this much per second ahead. A fruit that follows
its anchor was within 4 mm of the prediction 0.35 s on, and within 6-13 mm over 1 s (orchard
10717 at sway 0.04, 10 s of every fruit); one that knocks into a neighbour is not."""
ESCAPE_TILTS_DEG = (30.0, 60.0, 90.0)
"""Tilts from the pull line of the escape lines tried when the pull line is not clear."""
STEP_OFF_M = (0.02, 0.04)
"""Where no straight way back keeps the held fruit clear (it is wedged between a leaf and a
branch), the cup first steps this far aside, in one of the STEP_OFF_TRIES directions (of
STEP_OFF_DIRECTIONS) that take the held fruit furthest from the tree, and then backs out
parallel to the pull line; where that does not pass, the step alone, if it ends with the fruit
clear (the drop's motion is planned from wherever the retreat ends)."""
STEP_OFF_DIRECTIONS = 32
STEP_OFF_TRIES = 6
ESCAPE_LENGTHS = (1.0, 2.0 / 3.0, 1.0 / 3.0)
"""Lengths of the pull line and of an escape line tried, as parts of the way back: a shorter
one that ends with the held fruit clear (`way_back_clear`) is enough for the drop's motion to
start there."""


class WayBack(NamedTuple):
    """A retreat: fractions `start` to `end` of joint path `path`, `length_m` of TCP travel,
    at a mean TCP speed of `speed_mps`."""

    path: np.ndarray
    start: float
    end: float
    along: str
    length_m: float
    speed_mps: float = RETREAT_SPEED_MPS
    sway_gap_m: float = float("inf")
    """`_sway_gap`: the least predicted gap to a swaying fruit (negative: short of clear)."""


class WayBackMotions:
    """The pull line and the retreat with the fruit of `PickEpisode` (see the module
    docstring)."""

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
        along the checked pull line to the pre-grasp distance. With no way back yet, or none
        that the swaying fruit are predicted to let through while holding still is, the arm
        holds still and looks again (RETREAT_WAIT_S)."""
        q = self.exec.q()
        checker = self.planner.arm_checker(q, self.others(), None, payload=payload)
        end = min(1.0, (STANDOFF_M + CONTACT_DEPTH_M) / max(length_m, 1e-9))
        if end <= progress or (not always and checker.valid(q[self.robot.arm_slice][None])[0]):
            return ""
        self._retreated = True
        back = (end - progress) * length_m
        way = self._way_back(fruit, line, progress, end, back, payload)
        polls = 0
        while polls < round(RETREAT_WAIT_S / CHASE_POLL_S) and (
            way is None or (way.sway_gap_m < 0.0 and self._still_clear_of_the_sway(payload))
        ):  # it all settles; a swaying fruit in the way swings off
            hold = np.vstack([self.exec.target, self.exec.target])
            self.motion.follow_line(hold, CHASE_POLL_S, out, settle_s=0.0)
            polls += 1
            way = self._way_back(fruit, line, progress, end, back, payload)
        waited = polls * CHASE_POLL_S
        if way is None:
            return (f"retreat: no way back keeps the fruit in the cup clear of the tree (held"
                    f" still {waited:.1f} s)")  # fmt: skip
        if waited:
            self._event(f"{fruit.name}: a way back after holding still {waited:.1f} s")
        if way.sway_gap_m < 0.0:
            self._event(f"{fruit.name}: no way back is predicted to keep the held fruit clear"
                        f" of the swaying fruit (short by {-way.sway_gap_m * 100:.1f} cm);"
                        " taking the one that comes closest", "WARN")  # fmt: skip
        self._event(f"{fruit.name}: retreat {way.length_m * 100:.1f} cm {way.along}"
                    f" at {way.speed_mps:.2f} m/s")  # fmt: skip
        res = self.motion.follow_line(
            way.path, line_duration(way.length_m, way.speed_mps), out, start=way.start,
            end=way.end,
        )  # fmt: skip
        if res.stopped_by:
            self.motion.back_out(res.executed, f"retreat: {res.stopped_by}", out)
            return f"retreat: stopped, {res.stopped_by}"
        self.motion.arm_history.append(res.executed)
        return ""

    def _way_back(
        self,
        fruit: Fruit,
        line: np.ndarray,
        progress: float,
        end: float,
        back_m: float,
        payload: Payload,
    ) -> WayBack | None:
        """The way the cup backs out with the fruit in it (`_ways_back`, in that order, each
        at RETREAT_SPEEDS_MPS): the first that the swaying fruit are predicted to let through
        (`_sway_gap`), else the one predicted to come closest; None where none keeps the held
        fruit clear of the tree."""
        best = None
        for way in self._ways_back(fruit, line, progress, end, back_m, payload):
            for speed in RETREAT_SPEEDS_MPS:
                timed = way._replace(speed_mps=speed)
                timed = timed._replace(sway_gap_m=self._sway_gap(timed, payload))
                if timed.sway_gap_m >= 0.0:
                    return timed
                if best is None or timed.sway_gap_m > best.sway_gap_m:
                    best = timed
        return best

    def _ways_back(
        self,
        fruit: Fruit,
        line: np.ndarray,
        progress: float,
        end: float,
        back_m: float,
        payload: Payload,
    ) -> Iterator[WayBack]:
        """The paths the cup may back out along with the fruit in it, in order: the rest of
        the checked pull line where it keeps the held fruit clear (`way_back_clear`, the fruit
        where the suction weld holds it: a swaying fruit is taken off its nominal place, and
        the line the stance search checked can then pass a leaf, orchard seed 10202 at sway
        0.02: apple_1_1_1 touched leaf_1_1_occ1), else as much of it as ends with the fruit
        clear (ESCAPE_LENGTHS: orchard 20017 at sway 0.04, apple_0_0_1 kept 9 mm or more from
        everything along the whole line, 19 mm at 0.6 of it, and was let go for the 9 mm at
        its end); then, for each direction of
        `_escape_directions`, a checked straight line (as long, else shorter: ESCAPE_LENGTHS),
        tilted from the pull line towards where the held fruit's clearance grows, or straight
        up, that keeps it clear. Lazily: an escape line is solved only when asked for."""
        hanging = self.others()
        pull_clear = False
        for part in ESCAPE_LENGTHS:  # the whole way back, else as far as clears the fruit
            stop = progress + (end - progress) * part
            rest = path_samples(line, progress, stop, RETREAT_SAMPLES)
            if self.planner.way_back_clear(rest[::-1], fruit, hanging, payload):
                pull_clear = True
                along = "the pull line" if part == 1.0 else f"{part:.2f} of the pull line"
                yield WayBack(line, progress, stop, f"along {along}", back_m * part)
                break
        q = self.exec.q()
        tcp = self.data.site_xpos[self.world.tcp_site].copy()
        ends = self.motion.tcp_points(line[[0, -1]])
        axis = (ends[0] - ends[1]) / max(float(np.linalg.norm(ends[0] - ends[1])), 1e-9)
        cup = self.robot.tcp_pose(q).rotation[:, 2]  # every line holds the way the cup points:
        # the pull line, where it is the approach reversed and that was re-aimed at a swaying
        # fruit, runs off it (trellis 22106 at sway 0.04, tomato_0_0: each escape line, held
        # at the pull line's direction, turned the wrist 0.7-0.9 rad at once and was refused)
        why = ("a swaying fruit would meet it there" if pull_clear
               else "the pull line would bring the held fruit too close to the tree")  # fmt: skip
        for k, direction in enumerate(self._escape_directions(fruit, axis, q, payload, hanging)):
            for part in ESCAPE_LENGTHS:  # the whole way back, else as far as clears the fruit
                end_tcp = tcp + direction * back_m * part
                alt, _ = self.planner.checked_line(q, end_tcp, cup, hanging, fruit, escape=True)
                if alt is None or not self.planner.way_back_clear(
                    alt[::-1], fruit, hanging, payload
                ):
                    continue
                along = f"along escape line {k + 1} at {part:.2f} ({why})"
                yield WayBack(alt, 0.0, 1.0, along, back_m * part)
                break
        yield from self._step_aside_ways(fruit, q, tcp, axis, cup, back_m, payload, hanging, why)

    def _step_aside_ways(self, fruit: Fruit, q: np.ndarray, tcp: np.ndarray, axis: np.ndarray,
                         cup: np.ndarray, back_m: float, payload: Payload, hanging: list,
                         why: str) -> Iterator[WayBack]:  # fmt: skip
        """`_ways_back`'s last resort (STEP_OFF_M): a checked step aside, then a checked line
        back parallel to the pull line (-axis), else the step alone where it ends clear;
        every line held at the cup's axis `cup`."""
        for step in STEP_OFF_M:  # a step off what holds the fruit in, then back
            for away in self._step_off_directions(fruit, q, payload, hanging, step):
                first, _ = self.planner.checked_line(
                    q, tcp + away * step, cup, hanging, fruit, escape=True
                )  # fmt: skip
                if first is None:
                    continue
                for part in ESCAPE_LENGTHS:
                    end_tcp = tcp + away * step - axis * back_m * part
                    second, _ = self.planner.checked_line(
                        first[-1], end_tcp, cup, hanging, fruit, escape=True
                    )  # fmt: skip
                    if second is None:
                        continue
                    path = np.vstack([first, second[1:]])
                    if not self.planner.way_back_clear(path[::-1], fruit, hanging, payload):
                        continue
                    along = (f"{step * 100:.0f} cm aside, then {part:.2f} of the way back"
                             f" ({why})")  # fmt: skip
                    yield WayBack(path, 0.0, 1.0, along, step + back_m * part)
                    break
                else:  # no way back from there: the step alone, where it ends clear
                    if self.planner.way_back_clear(first[::-1], fruit, hanging, payload):
                        yield WayBack(first, 0.0, 1.0, f"{step * 100:.0f} cm aside ({why})", step)

    def _sway_gap(self, way: WayBack, payload: Payload) -> float:
        """The least predicted gap, less SWAY_PASS_MARGIN_M and SWAY_DRIFT_MPS x the time
        ahead, between the held fruit backed out along `way` and every fruit swaying on its
        stem (`SwayDriver.ahead`, each control period of the motion as `follow_path` times
        it); inf with nothing swaying. The planning world keeps the held fruit no closer to a
        neighbour's sway envelope than it hung, and a fruit that hangs inside that envelope
        can be met in it: orchard 10717 at sway 0.04, apple_1_1_0 was touched by
        apple_1_1_1, 0.3 s into a retreat that began as that neighbour turned towards it."""
        if not self.sway.active:
            return float("inf")
        duration = line_duration(way.length_m, way.speed_mps)
        later = np.append(np.arange(0.0, duration, CONTROL_PERIOD_S), duration)
        qs = motion_samples(way.path, way.start, way.end, duration, later)
        return self._sway_gap_at(self.planner.held_centers(qs, payload), later, payload.radius)

    def _still_clear_of_the_sway(self, payload: Payload) -> bool:
        """Whether holding the fruit still where the cup has it is predicted to stay clear of
        the swaying fruit over the next two polls (`_sway_gap`)."""
        if not self.sway.active:
            return True
        center = self.planner.held_centers(self.exec.q()[None], payload)
        later = np.arange(0.0, 2 * CHASE_POLL_S + 1e-9, CONTROL_PERIOD_S)
        points = np.repeat(center, len(later), axis=0)
        return self._sway_gap_at(points, later, payload.radius) >= 0.0

    def _sway_gap_at(self, points: np.ndarray, later: np.ndarray, radius: float) -> float:
        """`_sway_gap` of a sphere of `radius` at points[i] `later[i]` seconds from now."""
        now = float(self.data.time)
        gap = float("inf")
        for k, other, pos, swaying in self._loose_fruit():
            if not swaying:
                continue  # off its stem: still, an obstacle of the planning world
            centres = self.sway.ahead(k, now, pos, later)
            apart = np.linalg.norm(points - centres, axis=1) - radius - other.radius
            gap = min(gap, float(np.min(apart - SWAY_PASS_MARGIN_M - SWAY_DRIFT_MPS * later)))
        return gap

    def _step_off_directions(
        self, fruit: Fruit, q: np.ndarray, payload: Payload, hanging: list, step_m: float
    ) -> list[np.ndarray]:
        """Up to STEP_OFF_TRIES unit directions (of STEP_OFF_DIRECTIONS spread over the
        sphere) that a step of `step_m` along takes the held fruit furthest from the tree,
        best first; only those that take it further than it is now."""
        world = self.planner.world_environment(hanging, fruit)
        center = self.planner.held_centers(q[None], payload)[0]
        dirs = _sphere_directions(STEP_OFF_DIRECTIONS)
        gaps = points_clearance(np.vstack([center, center + step_m * dirs]), world)
        order = np.argsort(-gaps[1:], kind="stable")
        return [dirs[i] for i in order[:STEP_OFF_TRIES] if gaps[1 + i] > gaps[0]]

    def _escape_directions(
        self, fruit: Fruit, axis: np.ndarray, q: np.ndarray, payload: Payload, hanging: list
    ) -> list[np.ndarray]:
        """Unit directions for the cup to back out along from q: the pull line (-axis) tilted
        by ESCAPE_TILTS_DEG towards the gradient of the held fruit's clearance (finite
        differences over the planning world), then straight up."""
        world = self.planner.world_environment(hanging, fruit)
        center = self.planner.held_centers(q[None], payload)[0]
        h = 0.005
        probes = np.vstack([center + h * np.eye(3), center - h * np.eye(3)])
        gap = points_clearance(probes, world)
        grad = (gap[:3] - gap[3:]) / (2 * h)
        side = grad - np.dot(grad, axis) * axis
        out = []
        if np.linalg.norm(side) > 1e-9 and np.all(np.isfinite(side)):
            side /= np.linalg.norm(side)
            for tilt in np.radians(ESCAPE_TILTS_DEG):
                out.append(-axis * np.cos(tilt) + side * np.sin(tilt))
        out.append(np.array([0.0, 0.0, 1.0]))
        return out


def _sphere_directions(n: int) -> np.ndarray:
    """(n, 3) unit vectors spread evenly over the sphere (a Fibonacci lattice)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(1.0 - z * z)
    phi = np.pi * (3.0 - np.sqrt(5.0)) * k
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])
