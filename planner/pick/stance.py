"""Choose where the base stands to pick a fruit: a whole-body IK pre-grasp that is collision-free,
on free floor, with a straight, valid approach line to the fruit.

Candidates: approach directions around the horizontal bearing from the base to the fruit
(BEARING_OFFSETS), tilted up or down (TILTS), with the base seeded behind the pre-grasp point so
that the fruit is ahead of the arm. Whole-body IK then places base and arm together. Candidates
are tried cheapest-first (base travel + arm motion from home), and the first that passes every
check is taken (`check_candidate`: the reachability oracle in `reach_oracle` judges with the same
tests). The reason for the last failure is kept for the fruit's record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD, ValidityChecker
from picksim.planner.pick.batch_ik import solve_axis
from picksim.planner.pick.cartesian import cartesian_line
from picksim.robots.ik import IKSolver, IKTarget
from picksim.robots.robot import Robot

Travel = Callable[[np.ndarray], np.ndarray]

STANDOFF_M = 0.10
"""Distance from the fruit surface to the TCP at the pre-grasp pose."""
CONTACT_DEPTH_M = -0.002
"""Where the cup stops relative to the fruit surface (negative: a gap). Suction seals across a
small gap; pressing into the fruit would leave a contact penetration that the weld holds and
that kicks the fruit away when the suction is released."""
BEARING_OFFSETS = np.radians([0.0, 30.0, -30.0, 60.0, -60.0])
TILTS = np.radians([0.0, 25.0, -25.0, 45.0])
BASE_BACKOFF_M = (0.8, 1.0, 0.65)
"""Horizontal distance from the fruit to the base seed."""
ARM_WEIGHT = 0.3
"""Cost of one radian of arm motion relative to one metre of base travel."""


def arm_seeds(robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    """The stance IK's arm seeds: the robot's open-elbow reach pose (from the folded home pose,
    IK tends to stay folded and run the forearm into the shoulder), then its home pose."""
    return (robot.reach_arm_q, robot.home_arm_q)


BASE_POSE_TOLERANCE = (0.01, 0.01, 0.01)
"""(m, m, rad): how far from a stance the base may stop. A stance must stay valid that far off
(pre-grasp and folded arm): orchard seed 2027 stopped 5 mm and 4 mrad off a stance whose folded
arm was free by less than that under the planning model, then "in collision" at the real pose:
no arm motion could start and the base could not leave, so every later fruit failed."""


LINE_POSE_TOLERANCE = (0.003, 0.003, 0.003)
"""(m, m, rad): how far off its stance the base may stop with the approach line still free
(the base stops within 2 mm; the pre-grasp's own test takes BASE_POSE_TOLERANCE)."""


@dataclass(frozen=True)
class Stance:
    q_pregrasp: np.ndarray
    approach: np.ndarray
    """(K, nq) joint waypoints from the pre-grasp to contact."""
    axis: np.ndarray
    contact_point: np.ndarray
    cost: float
    candidates_tried: int


@dataclass(frozen=True)
class StanceFailure:
    reason: str
    candidates_tried: int
    ik_failures: int
    stance_exists: bool = False
    """A stance passed every test but the arm's path from home, which the arm planner did not
    find: the fruit is reachable (the reachability oracle says so too) and the planner
    failed, not the fruit."""


def _axis(bearing: float, tilt: float) -> np.ndarray:
    return np.array([np.cos(tilt) * np.cos(bearing), np.cos(tilt) * np.sin(bearing), np.sin(tilt)])


def stance_candidates(fruit_pos: np.ndarray, base_xy: np.ndarray, travel: Travel):
    """Every (heuristic, axis, base seed xy, bearing) of the fast search, cheapest first (the
    base seed faces the fruit: yaw = bearing)."""
    d = fruit_pos[:2] - base_xy
    bearing0 = float(np.arctan2(d[1], d[0])) if np.linalg.norm(d) > 1e-6 else 0.0
    out = []
    for off in BEARING_OFFSETS:
        for tilt in TILTS:
            for back in BASE_BACKOFF_M:
                bearing = bearing0 + off
                axis = _axis(bearing, tilt)
                xy = fruit_pos[:2] - back * np.array([np.cos(bearing), np.sin(bearing)])
                out.append((0.2 * abs(off) + 0.1 * abs(tilt), axis, xy, bearing))
    drive = travel(np.array([c[2] for c in out]))
    out = [(h + float(d), *rest) for (h, *rest), d in zip(out, drive)]
    out.sort(key=lambda c: c[0])
    return out


STAY_BEARING_OFFSETS = np.radians([0.0, 30.0, -30.0])
STAY_DISTANCE_M = (0.35, 1.1)
"""A fruit whose horizontal distance from the base is in this range is first tried from where
the base stands (the fast search seeds bases 0.65-1.0 m off)."""


def find_stay_stance(
    solver: IKSolver,
    fruit_pos: np.ndarray,
    fruit_radius: float,
    base_q: np.ndarray,
    checker: ValidityChecker,
    base_ok: Callable[[np.ndarray], bool],
    rng: np.random.Generator,
    drive_check: Callable[[np.ndarray], str] | None = None,
    arm_check: Callable[[np.ndarray], str] | None = None,
    line_check: Callable[[np.ndarray], str] | None = None,
) -> Stance | StanceFailure:
    """A stance with the base where it is (no drive): arm-only IK for approach axes around
    the bearing from the base to the fruit, judged by the same tests as every stance
    (`check_candidate`). Fruit that one base pose reaches are so picked from it, one after
    the other, and the base drives only when none of the rest is in reach."""
    robot = solver.robot
    fruit_pos, base_q = np.asarray(fruit_pos, dtype=float), np.asarray(base_q, dtype=float)
    d = fruit_pos[:2] - base_q[:2]
    if not STAY_DISTANCE_M[0] <= float(np.hypot(*d)) <= STAY_DISTANCE_M[1]:
        return StanceFailure("out of reach of the base where it stands", 0, 0)
    bearing0 = float(np.arctan2(d[1], d[0]))
    reason, tried, ik_failures = "no candidate", 0, 0
    for off in STAY_BEARING_OFFSETS:
        for tilt in TILTS:
            tried += 1
            axis = _axis(bearing0 + off, tilt)
            pre, contact = pregrasp_and_contact(fruit_pos, fruit_radius, axis)
            for arm_seed in arm_seeds(robot):
                seed = base_q.copy()
                seed[robot.arm_slice] = arm_seed
                seed[robot.arm_slice.start] += bearing0 - base_q[2]  # shoulder toward the fruit
                res = solve_axis(solver, IKTarget(pre, axis=axis), seed, mode="arm", rng=rng,
                                 n_seeds=1)  # fmt: skip
                if not res.ok:
                    ik_failures += 1
                    reason = f"no IK solution for the pre-grasp ({res.reason})"
                    continue
                q = toward_home(robot, res.q)
                line, why = check_candidate(
                    solver,
                    q,
                    contact,
                    axis,
                    checker,
                    base_ok,
                    drive_check,
                    arm_check,
                    line_check,
                )
                if line is None:
                    reason = why
                    continue
                arm_motion = float(np.linalg.norm(q[robot.arm_slice] - robot.home_arm_q))
                return Stance(q, line, axis, contact, ARM_WEIGHT * arm_motion, tried)
    return StanceFailure(reason, tried, ik_failures)


def toward_home(robot: Robot, q: np.ndarray) -> np.ndarray:
    """The whole-body configuration q with its arm turned to the 2 pi equivalents nearest home
    (`Robot.arm_turned_toward`): a stance's pre-grasp is reached from home (the stance's
    tests ask for that path), and the same placement a turn farther off can sit where the
    arm planner finds no way in (shelf 12600, a wrist at 4.26 rad for -2.02)."""
    q = np.array(q, dtype=float)
    q[robot.arm_slice] = robot.arm_turned_toward(q[robot.arm_slice])
    return q


def pregrasp_and_contact(
    fruit_pos: np.ndarray, fruit_radius: float, axis: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The TCP at the pre-grasp (STANDOFF_M off the fruit surface, behind it along `axis`) and
    where the approach line ends (the cup at the surface, CONTACT_DEPTH_M off it)."""
    pre = fruit_pos - axis * (fruit_radius + STANDOFF_M)
    contact = fruit_pos - axis * (fruit_radius - CONTACT_DEPTH_M)
    return pre, contact


def check_candidate(
    solver: IKSolver,
    q: np.ndarray,
    contact: np.ndarray,
    axis: np.ndarray,
    checker: ValidityChecker,
    base_ok: Callable[[np.ndarray], bool],
    drive_check: Callable[[np.ndarray], str] | None = None,
    arm_check: Callable[[np.ndarray], str] | None = None,
    line_check: Callable[[np.ndarray], str] | None = None,
) -> tuple[np.ndarray | None, str]:
    """Every test a stance must pass, for the whole-body pre-grasp q (an IK solution): the base
    on the floor; q and q with the arm folded collision-free; the arm clear of the chassis and
    bin (`arm_check`); a straight approach line from q's TCP to `contact` along `axis`, valid at
    DEFAULT_EDGE_RESOLUTION_RAD, and clear of what `line_check` tests (the arm against the
    robot's own chassis and bin); the base able to drive there (`drive_check`).

    Returns (approach line (K, nq), "") or (None, why). `find_stance` and the reachability
    oracle (`planner.pick.reach_oracle`) both judge candidates with it."""
    why = _check(q, solver.robot, checker, base_ok, arm_check)
    if why:
        return None, why
    line, why = cartesian_line(solver, q, contact, axis)
    if line is None:
        return None, f"approach line: {why}"
    if not np.all(checker.edges_valid(line[:-1], line[1:], DEFAULT_EDGE_RESOLUTION_RAD)):
        return None, "approach line in collision"
    off = base_pose_errors(line, LINE_POSE_TOLERANCE)
    if not np.all(checker.edges_valid(off[:, :-1].reshape(-1, line.shape[1]),
                                      off[:, 1:].reshape(-1, line.shape[1]),
                                      DEFAULT_EDGE_RESOLUTION_RAD)):  # fmt: skip
        return None, "approach line in collision a base tracking error away"
    why = line_check(line) if line_check is not None else ""
    if why:
        return None, f"approach line: {why}"
    why = drive_check(q) if drive_check is not None else ""
    if why:
        return None, f"base cannot get there: {why}"
    return line, ""


def base_pose_errors(q: np.ndarray, tolerance=BASE_POSE_TOLERANCE) -> np.ndarray:
    """(6, ..., nq): q (a configuration (nq,) or a path (K, nq)) with its base pose off by
    `tolerance` along x, y and yaw, each way. A stance's approach line is held to
    LINE_POSE_TOLERANCE: the line the episode falls back on when the base stopped that far off
    (shelf seed 9305, orange_0_0_3: 1.1 mm off, and the line that had passed the check at the
    stance grazed a board 1 cm short of the fruit)."""
    q = np.asarray(q, dtype=float)
    out = np.repeat(q[None], 6, axis=0)
    for k, step in enumerate(tolerance):
        out[2 * k, ..., k] += step
        out[2 * k + 1, ..., k] -= step
    return out


def _check(q, robot, checker, base_ok, arm_check) -> str:
    """Why the pre-grasp q is not a usable stance ("" if it is)."""
    if not base_ok(q[:2]):
        return f"base stance ({q[0]:.2f}, {q[1]:.2f}) is off the floor"
    arrive = q.copy()
    arrive[robot.arm_slice] = robot.home_arm_q
    ok = checker.valid(np.stack([q, arrive]))
    if not ok[0]:
        return "pre-grasp configuration in collision"
    if not ok[1]:
        return "the base cannot stand there with the arm folded (collision)"
    near = checker.valid(np.vstack([base_pose_errors(q), base_pose_errors(arrive)]))
    if not near[:6].all():
        return "pre-grasp configuration in collision a base tracking error away"
    if not near[6:].all():
        return "the base cannot stand there with the arm folded (collision a tracking error away)"
    why = arm_check(q) if arm_check is not None else ""
    return f"pre-grasp: {why}" if why else ""


def find_stance(
    solver: IKSolver,
    fruit_pos: np.ndarray,
    fruit_radius: float,
    base_q: np.ndarray,
    checker: ValidityChecker,
    base_ok: Callable[[np.ndarray], bool],
    rng: np.random.Generator,
    travel: Travel | None = None,
    drive_check: Callable[[np.ndarray], str] | None = None,
    arm_check: Callable[[np.ndarray], str] | None = None,
    max_candidates: int = 40,
    line_check: Callable[[np.ndarray], str] | None = None,
) -> Stance | StanceFailure:
    """The cheapest valid stance for a fruit, or why none was found.

    `checker` validates whole-body configurations (nq joints) against everything but the target
    fruit; `base_ok(xy)` says whether the base may stand there (inside the floor bounds);
    `travel(points)` is the driving distance from the base to each point (straight-line
    distance if not given), so stances on the near side of a tree row are tried first;
    `drive_check(q)`, when given, says why the base cannot drive to a stance ("" if it can);
    `arm_check(q)` what the arm at q collides with relative to the base ("" if nothing)."""
    robot = solver.robot
    fruit_pos = np.asarray(fruit_pos, dtype=float)
    base_q = np.asarray(base_q, dtype=float)
    reason, ik_failures, tried = "no candidate", 0, 0
    if travel is None:
        travel = lambda pts: np.linalg.norm(pts - base_q[:2], axis=1)  # noqa: E731
    for heuristic, axis, xy, bearing in stance_candidates(fruit_pos, base_q[:2], travel)[
        :max_candidates
    ]:
        tried += 1
        pre, contact = pregrasp_and_contact(fruit_pos, fruit_radius, axis)
        for arm_seed in arm_seeds(robot):
            seed = robot.configuration(xy[0], xy[1], bearing, arm_seed)
            res = solve_axis(
                solver, IKTarget(pre, axis=axis), seed, mode="whole-body", rng=rng, n_seeds=2
            )
            if not res.ok:
                ik_failures += 1
                reason = f"no IK solution for the pre-grasp ({res.reason})"
                continue
            q = toward_home(robot, res.q)
            line, why = check_candidate(
                solver, q, contact, axis, checker, base_ok, drive_check, arm_check, line_check
            )
            if line is None:
                reason = why
                continue
            arm_motion = float(np.linalg.norm(q[robot.arm_slice] - robot.home_arm_q))
            return Stance(q, line, axis, contact, heuristic + ARM_WEIGHT * arm_motion, tried)
    return StanceFailure(reason, tried, ik_failures)
