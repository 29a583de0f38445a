"""The picking path of an episode: a stance for every fruit, which fruit share one, and the
order that makes the drives between them cheapest (`order`).

1. Every fruit gets a stance from the pick planner's own search (the robot where it starts,
   every fruit hanging) under every test but the drive (`PickPlanner.plan_stance`; the
   drive is checked when the fruit comes up). A stance the floor grid has no driving
   distance to from the start is searched again with the drive test (`plan_visits`).
2. Fruit j can share fruit i's stance when the arm reaches j with the base where i's stance
   puts it (`find_stay_stance`, arm-only IK under the same tests). Close neighbours with no
   common stance get one searched for them together (`PickPlanner.plan_stance(partner=)`).
3. A share is declined where it costs the arm more than it saves the base: j's pre-grasp
   from i's stance can sit round the base or behind branches (orchard seed 9542: a shared
   pick whose arm paths, to the pre-grasp and then to the bin, took 4.9 and 5.8 s, where a
   drive of ~2.5 s to the fruit's own stance was the alternative). The arm's path from home
   to each pre-grasp is planned and timed (`arm_seconds`), and the share kept only while
   SHARE_TRIPS x (its time - the time from j's own stance) <= the drive between the stances.
4. Fruit are grouped by the stance they are picked from (greedy set cover, `_groups`): one
   drive per group.
5. A drive costs the driving distance over the free floor (one Dijkstra per stance) and the
   turn, each as a rest-to-rest trapezoid within the base's limits; the slower of the two.
   Arm time is left out of the order: with the stances fixed, the order does not change it.
6. The order of the groups minimises the sum over the tour (`order.ORDERS`); inside a group
   the stance's own fruit goes first.

The episode then visits fruit in this order. Where the plan has the next fruit share a
stance, the episode stands at that stance (re-checked when its fruit comes up); every other
stance is searched from where the robot is then (cheaper from there than one planned from
the start), the base where it stands tried only after that search (the plan drives there).
A fruit that fails is skipped: the rest of the order stands.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from picksim.planner.arm.timing import path_move_s, trapezoid_s
from picksim.planner.pick.order import ORDERS, tour_cost
from picksim.planner.pick.stance import Stance
from picksim.robots.limits import BASE_ACCELERATION, BASE_VELOCITY
from picksim.scenes.model import Fruit

PARTNER_M = 0.6
"""Fruit this close (m) with no stance in common get a stance searched for them together."""
PARTNER_CANDIDATES = 8
"""How many stance candidates that joint search tries."""
SHARE_TRIPS = 2
"""A fruit picked from another's stance moves the arm to its pre-grasp and back to the bin:
the arm's extra time from there counts this many times against the drive that sharing saves
(`_decline_slow_shares`)."""


@dataclass(frozen=True)
class VisitPlan:
    """Fruit in visiting order, grouped by stance; the planned stances of the groups of more
    than one fruit (by their own fruit's name: the episode stands there; every other stance it
    searches from where the robot is when the fruit comes up); the estimated drive seconds of
    the order and of nearest-first over the same costs."""

    fruit: list[Fruit]
    groups: list[list[str]]
    """Fruit names by the stance they are picked from, in visiting order (the stance's own
    fruit first); the fruit with no stance are not in any group."""
    stances: dict[str, Stance]
    drive_s: float
    nearest_drive_s: float
    method: str
    seconds: float
    declined: int = 0
    """Shares the arm's time declined (`_decline_slow_shares`)."""

    def same_group(self, a: str | None, b: str) -> bool:
        """Whether fruit `a` and `b` are picked from one stance in this plan."""
        return any(a in g and b in g for g in self.groups)


def drive_seconds(distance_m: float, turn_rad: float) -> float:
    """The drive's time: translation and turn run together, the slower one counts."""
    return max(
        trapezoid_s(distance_m, BASE_VELOCITY[0], BASE_ACCELERATION[0]),
        trapezoid_s(turn_rad, BASE_VELOCITY[2], BASE_ACCELERATION[2]),
    )


def _turn(a: float, b: float) -> float:
    return abs(float(np.angle(np.exp(1j * (b - a)))))


def plan_visits(planner, fruit: list[Fruit], q: np.ndarray, hanging: list[Fruit],
                method: str, seed: int) -> VisitPlan:  # fmt: skip
    """The visiting order of `fruit` for `planner` (a `PickPlanner`) from configuration q
    (see the module docstring). Fruit with no stance go last, nearest-first among
    themselves (the episode tries them and records why they fail); so do fruit whose stance
    the floor grid has no driving distance to. The plan's stances are searched without the
    drive test: one the base cannot drive to (trellis seed 12300: behind the row, on a strip
    of floor too narrow for the grid's footprint disc) is searched again with it, and one
    still without a distance is not planned on (its costs would be infinite: the tour's
    estimate was inf, and the metrics could not be written)."""
    t0 = time.perf_counter()
    rng = np.random.default_rng([seed, 2])
    from_start = planner.base.distance_field(q[:2])

    def drivable(stance: Stance | object) -> bool:
        """A stance whose base pose the floor grid has a driving distance to from q."""
        if not isinstance(stance, Stance):
            return False
        return bool(np.isfinite(from_start(stance.q_pregrasp[None, :2])[0]))

    stances: dict[str, Stance] = {}
    for f in fruit:
        found = planner.plan_stance(f, q, hanging, rng)
        if not drivable(found):  # the full search (the drive tested), wide search included
            found = planner.stance(f, q, hanging, rng)
        if drivable(found):
            stances[f.name] = found
    have = [f for f in fruit if f.name in stances]
    rest = [f for f in fruit if f.name not in stances]
    n = len(have)
    stays: dict[tuple[int, int], Stance] = {}  # (i, j): j's stance from i's base pose

    def reach_row(i: int) -> None:
        base_q = _folded(planner, stances[have[i].name])
        for k in range(n):
            stays.pop((i, k), None)
            found = _stay(planner, have[k], base_q, hanging, rng) if k != i else None
            if found is not None:
                stays[(i, k)] = found

    for i in range(n):
        reach_row(i)
    share = np.zeros((n, n), dtype=bool)  # share[i, j]: j can be picked from i's stance
    for i, j in stays:
        share[i, j] = True
    for i in range(n):  # close neighbours with no common stance yet: look for one
        for j in range(n):
            near = np.linalg.norm(np.subtract(have[i].pos, have[j].pos)) <= PARTNER_M
            if i >= j or not near or share[i, j] or share[j, i]:
                continue
            found = planner.plan_stance(have[i], q, hanging, rng, have[j], PARTNER_CANDIDATES)
            if drivable(found):
                stances[have[i].name] = found
                reach_row(i)
                share[i, :] = [(i, k) in stays for k in range(n)]
                share[i, j] = True
    poses = np.array([stances[f.name].q_pregrasp[:3] for f in have]).reshape(-1, 3)
    fields = [planner.base.distance_field(p[:2]) for p in poses]
    declined = _decline_slow_shares(planner, have, stances, stays, share, poses, fields, hanging)
    groups = _groups(share)
    owners = [g[0] for g in groups]
    poses = poses[owners]
    first = from_start(poses[:, :2])
    start = np.array([drive_seconds(d, _turn(q[2], p[2])) for d, p in zip(first, poses)])
    cost = np.zeros((len(groups), len(groups)))
    for i in range(len(groups)):
        travel = fields[owners[i]](poses[:, :2])
        for j in range(len(groups)):
            if i != j:
                cost[i, j] = drive_seconds(travel[j], _turn(poses[i, 2], poses[j, 2]))
    picked = ORDERS[method](start, cost, seed) if groups else np.zeros(0, np.int64)
    nearest = ORDERS["nearest"](start, cost) if groups else picked
    xy = q[:2]
    rest.sort(key=lambda f: float(np.hypot(f.pos[0] - xy[0], f.pos[1] - xy[1])))
    shared = {have[g[0]].name: stances[have[g[0]].name] for g in groups if len(g) > 1}
    return VisitPlan(
        [have[k] for g in picked for k in groups[g]] + rest,
        [[have[k].name for k in groups[g]] for g in picked],
        shared,
        tour_cost(picked, start, cost),
        tour_cost(nearest, start, cost),
        method,
        time.perf_counter() - t0,
        declined,
    )


def _groups(share: np.ndarray) -> list[list[int]]:
    """Fruit grouped by the stance they are picked from: greedily, the stance (of a fruit not
    yet grouped) that reaches the most fruit not yet grouped, its own fruit first; ties to
    the lower index. Every fruit in exactly one group."""
    n = len(share)
    left = np.ones(n, dtype=bool)
    reach = share | np.eye(n, dtype=bool)
    groups = []
    while left.any():
        counts = np.where(left, (reach & left).sum(axis=1), -1)
        owner = int(np.argmax(counts))
        members = [owner, *(j for j in np.flatnonzero(reach[owner] & left) if j != owner)]
        groups.append([int(j) for j in members])
        left[members] = False
    return groups


def _folded(planner, stance: Stance) -> np.ndarray:
    q = stance.q_pregrasp.copy()
    q[planner.robot.arm_slice] = planner.robot.home_arm_q
    return q


def _stay(planner, fruit: Fruit, base_q: np.ndarray, hanging: list[Fruit],
          rng: np.random.Generator) -> Stance | None:  # fmt: skip
    """The stance from which the arm reaches `fruit` with the base at base_q's pose, under
    every stance test but the drive (the base is there already; the episode checks the arm's
    path when it gets there), or None."""
    found = planner.stay_stance(fruit, base_q, hanging, rng, drive=False)
    return found if isinstance(found, Stance) else None


def arm_seconds(planner, stance: Stance, hanging: list[Fruit]) -> float:
    """The arm's estimated seconds from home to the stance's pre-grasp, over the path the
    planner finds (`pregrasp_path`, the usual budget: deterministic); inf without one."""
    plan = planner.pregrasp_path(stance.q_pregrasp, hanging)
    if not plan.solved:
        return float("inf")
    lim, arm = planner.robot.limits, planner.robot.arm_slice
    return path_move_s(plan.waypoints, lim.velocity[arm], lim.acceleration[arm])


def _decline_slow_shares(planner, have: list[Fruit], stances: dict[str, Stance],
                         stays: dict[tuple[int, int], Stance], share: np.ndarray,
                         poses: np.ndarray, fields: list, hanging: list[Fruit]) -> int:  # fmt: skip
    """Unset share[i, j] where picking j from i's stance costs the arm more than the drive
    to j's own stance saves (SHARE_TRIPS x the difference of their `arm_seconds`); how many
    were unset. A share whose arm path is not found is declined; one whose own stance has
    none is kept."""
    own: dict[int, float] = {}
    declined = 0
    for i, j in zip(*np.nonzero(share)):
        there = stays.get((int(i), int(j)))
        if there is None:  # a partner stance: reaches j by construction
            continue
        if j not in own:
            own[j] = arm_seconds(planner, stances[have[j].name], hanging)
        extra = arm_seconds(planner, there, hanging)
        if np.isinf(own[j]):
            continue
        saved = drive_seconds(float(fields[i](poses[j : j + 1, :2])[0]),
                              _turn(poses[i, 2], poses[j, 2]))  # fmt: skip
        if SHARE_TRIPS * (extra - own[j]) > saved:
            share[i, j] = False
            declined += 1
    return declined
