"""A reachability oracle: can ANY stance pick this fruit, judged by the stance search's own tests?

The fast stance search (`stance.find_stance`) tries 40 candidates around the bearing from where
the robot is. This oracle searches far wider, slowly and deterministically, for one stance per
fruit (an existence question: it stops at the first valid one) with exactly the same acceptance
tests (`stance.check_candidate`): whole-body IK to the pre-grasp, the base on the floor and able
to stand there with the arm folded, the arm clear of the chassis and bin, a straight approach
line collision-free at DEFAULT_EDGE_RESOLUTION_RAD, and a base path from the robot's START pose.

It judges against the static world only (scene primitives and bins, inflated as the pick
planner inflates them): other fruit are not obstacles, since they may be picked first. So it is
an upper bound: a fruit the oracle calls unreachable cannot honestly be reached by the fast
search, which sees hanging fruit as obstacles; a reachable one may still be out of the fast
search's 40 candidates or blocked by fruit.

Search space, most likely first (levels), each candidate = approach axis x base seed x arm seed:
0. the fast search's own 60 candidates from the start pose (all its bearings, tilts, back-offs);
1. AXIS_BEARINGS_DEG x AXIS_TILTS_DEG approach axes over the full circle (axes whose approach
   corridor is clearest first), base 0.8 m behind the pre-grasp facing the fruit;
2. and 3. more base seeds on rings of BASE_RADII_M around the fruit, to the side of the approach
   (BASE_SIDE_DEG) and yawed (BASE_YAW_DEG);
4. EXTRA_ARM_SEEDS more arm seeds (uniform in +-pi, from a Generator seeded by scene seed and
   fruit name: a fruit's answer does not depend on which other fruit are asked about).
Whole-body IK from each seed (`stance.arm_seeds`: the robot's reach and home poses, then the
extra ones) moves base and
arm together; the seed only picks the basin. Work is counted, never timed: `max_ik_solves` whole-
body IK solves per fruit; the answer says whether the search space was exhausted or the budget.

Exact pruning before any IK (each provably implies a failed acceptance test, so it only saves
time): the pre-grasp farther from every base pose on the floor than the arm can reach (sum of the
chain's link offsets); the cup's own spheres (tool and wrist 3, which are rigid with the TCP and
centred on its axis, whatever the roll) inside an obstacle at the pre-grasp or anywhere on the
approach line. Seeds off the floor, with the folded robot's footprint on an obstacle, or out of
the arm's reach are skipped (another seed covers them: IK moves the base).

Speed (the stance search's tests in Python cost 2-50 ms per candidate; the oracle judges up to
~10,000 per fruit): candidates are judged in batches. `BatchIK` is IKSolver's damped least squares
compiled (same error, damping, step clamp, stall rule; solutions agree to 1e-12), for the pre-
grasp and for `cartesian_line`'s approach lines; the cheap tests run on the whole batch, then
the necessary ones that are cheap or remembered (the arm test, the drive test: a pose whose
nearby free floor lies in no region connected to the start cannot be driven to); only what
passes all of them goes to IKSolver (which has the last word on a solution) and to
`check_candidate`, which judges it in full. The reasons counted are the first test a candidate
failed in that order.

May import planner (pick planner, stance, Cartesian lines), robots and scenes; never mujoco or
rerun.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Iterator, Sequence

import numpy as np
import pinocchio as pin
from scipy import ndimage

from picksim.planner.collision.environment import Environment
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.pick.base_path import ESCAPE_RADIUS_M
from picksim.planner.pick.batch_ik import BatchIK
from picksim.planner.pick.cartesian import POINT_SPACING_M
from picksim.planner.pick.pick_planner import PickPlanner
from picksim.planner.pick.reach_candidates import oracle_candidates, point_distances
from picksim.planner.pick.reach_verdict import (
    FOLDED_IN_COLLISION,
    IN_COLLISION,
    LINE_IK,
    LINE_IN_COLLISION,
    LINE_JUMP,
    NO_IK,
    OFF_FLOOR,
    FruitReach,
    SearchTally,
    reachable,
    reason_class,
    unreachable,
)
from picksim.planner.pick.stance import (
    arm_seeds,
    check_candidate,
    pregrasp_and_contact,
    toward_home,
)
from picksim.robots.ik import IKTarget
from picksim.robots.robot import Robot
from picksim.scenes.model import Fruit, Scene

IK_MAX_ITERS = 40
"""Iterations per IK solve (the stance search allows 150): from a seed in the right basin IK
converges in about 10; a seed that needs more is usually in none, and the next seed is cheaper.
The acceptance tolerance is the stance search's."""
DEFAULT_MAX_IK_SOLVES = 60000
"""More than the whole search space of a fruit (about 52,000 candidates): by default the search
is exhaustive; a smaller budget trades completeness for time."""
IK_TOLERANCE = 1e-4
"""IKSolver.solve's default acceptance tolerance (what the stance search uses)."""
FIRST_CHUNK, MAX_CHUNK = 32, 512
"""Candidates are solved in batches, growing from the first (cheap early exits) to the last."""
PRUNE_TOLERANCE_M = 2e-3
"""Slack in the exact pruning for IK residuals (1e-4 m and rad at most)."""


Accept = Callable[[np.ndarray, np.ndarray, np.ndarray], tuple["np.ndarray | None", str]]
"""A further test of a stance that passed every other (`reach`): given its whole-body q, approach
axis and contact point, the q to take (q itself, or another arm branch of its pre-grasp), or
None and why not."""


class ReachOracle:
    """The oracle for one scene, from the robot's start pose (see the module docstring)."""

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        seed: int = 0,
        planner: PickPlanner | None = None,
        max_ik_solves: int = DEFAULT_MAX_IK_SOLVES,
        hanging: Sequence[Fruit] = (),
        start_q: np.ndarray | None = None,
    ) -> None:
        """`hanging` fruit are obstacles (none for the oracle: it judges the static world);
        `start_q` is where the robot is (default: the scene's start pose). With both, and a
        small `max_ik_solves`, this is the stance search's wide fallback (`wide_stance`)."""
        if max_ik_solves < 1:
            raise ValueError(f"max_ik_solves must be >= 1, got {max_ik_solves}")
        self.robot, self.scene, self.seed = robot, scene, int(seed)
        self.max_ik_solves = int(max_ik_solves)
        self.planner = planner or PickPlanner(robot, scene, "de-astar", seed)
        self.ik = self.planner.ik
        """The stance search's solver: approach lines are checked with it."""
        self.batch_ik = BatchIK(robot, IK_MAX_ITERS, self.ik.tol)
        self.line_ik = BatchIK(robot, self.ik.max_iters, self.ik.tol)
        b = scene.base_start
        self.hanging = list(hanging)
        self.start = (
            robot.configuration(b.x, b.y, b.yaw)
            if start_q is None
            else np.asarray(start_q, dtype=float).copy()
        )
        self.checker = self.planner.whole_body_checker([], None)
        """The world without the target (set per fruit in `reach`); its static obstacles are
        what the exact pruning uses (a subset of the obstacles: pruning stays exact)."""
        self.env: Environment = self.checker.arm_vs_world.environment
        self.travel = self.planner.base.distance_field(self.start[:2])
        self._labels, self._start_regions = self._floor_regions()
        self._tool_balls = self._cup_balls()
        self._pan_local, self._reach = self._arm_reach()

    # -- exact pruning -----------------------------------------------------------------------
    def _cup_balls(self) -> np.ndarray:
        """(B, 2) rows (z along the TCP axis, radius) of balls that the arm's spheres rigid with
        the TCP contain at every roll about the axis: a sphere centred rho off the axis with
        radius r contains the on-axis ball of radius r - rho."""
        model, tcp = self.robot.model, self.robot.model.frames[self.robot.tcp_frame_id]
        spheres = self.planner.spheres
        rows = []
        for link in spheres.links:
            fid = model.getFrameId(link)
            if fid >= len(model.frames) or model.frames[fid].parentJoint != tcp.parentJoint:
                continue
            placement = model.frames[fid].placement
            for c, r in zip(spheres.centers[link], spheres.radii[link]):
                p = tcp.placement.actInv(placement.act(np.asarray(c, dtype=float)))
                inner = float(r) - float(np.hypot(p[0], p[1]))
                if inner > PRUNE_TOLERANCE_M:
                    rows.append((float(p[2]), inner))
        return np.array(rows).reshape(-1, 2)

    def _arm_reach(self) -> tuple[np.ndarray, float]:
        """The first arm joint's origin in the base frame, and a bound on the TCP's distance
        from it (the sum of the chain's offsets beyond it: rotations keep lengths)."""
        model = self.robot.model
        first = self.robot.arm_slice.start
        joints = [j for j in range(1, model.njoints) if model.joints[j].idx_q >= first]
        data = model.createData()
        pin.forwardKinematics(model, data, self.robot.configuration(0.0, 0.0, 0.0))
        pan = np.array(data.oMi[joints[0]].translation)
        reach = sum(float(np.linalg.norm(model.jointPlacements[j].translation)) for j in joints[1:])
        reach += float(np.linalg.norm(model.frames[self.robot.tcp_frame_id].placement.translation))
        return pan, reach

    def _out_of_reach(self, pre: np.ndarray) -> bool:
        """No base pose on the floor puts the first arm joint within reach of `pre`."""
        f, h = self.scene.floor, float(np.hypot(*self._pan_local[:2]))
        dx = max(f.xmin - h - pre[0], 0.0, pre[0] - f.xmax - h)
        dy = max(f.ymin - h - pre[1], 0.0, pre[1] - f.ymax - h)
        dz = pre[2] - self._pan_local[2]
        return float(np.sqrt(dx * dx + dy * dy + dz * dz)) > self._reach + PRUNE_TOLERANCE_M

    def _cup_blocked(self, pre: np.ndarray, contact: np.ndarray, axis: np.ndarray) -> str:
        """Why every IK solution at this axis must fail, judged from the cup alone ("" if it
        may not): a ball of the cup inside an obstacle at the pre-grasp, or at a point of the
        approach line (the points `cartesian_line` solves for)."""
        if len(self._tool_balls) == 0 or len(self.env) == 0:
            return ""
        n = max(1, int(np.ceil(np.linalg.norm(contact - pre) / POINT_SPACING_M)))
        tcp = pre + (contact - pre) * (np.arange(n + 1) / n)[:, None]
        centres = tcp[:, None, :] + self._tool_balls[None, :, :1] * axis
        d = point_distances(centres.reshape(-1, 3), self.env).reshape(len(tcp), -1)
        hit = (d < self._tool_balls[None, :, 1] - PRUNE_TOLERANCE_M).any(axis=1)
        if hit[0]:
            return "pre-grasp configuration in collision (the cup, before IK)"
        if hit.any():
            return "approach line in collision (the cup, before IK)"
        return ""

    # -- candidates --------------------------------------------------------------------------
    def _candidates(self, fruit: Fruit, rng: np.random.Generator) -> Iterator[tuple]:
        return oracle_candidates(
            fruit, self.start[:2], self.travel, self.env, rng, arm_seeds(self.robot)
        )

    def _seed_ok(self, base: tuple[float, float, float], pre: np.ndarray, st: SearchTally) -> bool:
        """A base seed worth an IK solve: on the floor, the folded robot's footprint free, the
        pre-grasp within the arm's reach from it."""
        x, y, yaw = base
        if not self.planner.base.base_ok(np.array([x, y])):
            return False
        if base not in st.footprints:  # each base seed comes with every arm seed
            pose = np.array([[x, y, yaw]])
            st.footprints[base] = bool(self.checker.footprint.valid_poses(pose)[0])
        if not st.footprints[base]:
            return False
        c, s = np.cos(yaw), np.sin(yaw)
        px, py, pz = self._pan_local
        pan = np.array([x + c * px - s * py, y + s * px + c * py, pz])
        return float(np.linalg.norm(pre - pan)) <= self._reach

    # -- the acceptance tests ----------------------------------------------------------------
    def _floor_regions(self) -> tuple[np.ndarray, set[int]]:
        """Connected regions of the base planner's free floor cells, and those next to the
        start. 4-connected: the grid search's diagonals never cut a corner, so a diagonal
        step joins cells that a side cell joins too."""
        grid = self.planner.base.grid
        labels, _ = ndimage.label(~grid.blocked)
        return labels, set(self._regions_near(labels, self.start[:2])) - {0}

    def _regions_near(self, labels: np.ndarray, xy: np.ndarray) -> np.ndarray:
        """Labels of the cells within ESCAPE_RADIUS_M (a square) of xy: those the base planner
        may connect xy to by a straight line."""
        grid = self.planner.base.grid
        c = grid.world_to_cell(np.asarray(xy, dtype=float)[None])[0]
        r = int(np.ceil(ESCAPE_RADIUS_M / grid.resolution))
        lo = np.maximum(c - r, 0)
        hi = np.minimum(c + r + 1, labels.shape)
        if np.any(hi <= lo):
            return np.zeros(0, dtype=int)
        return np.unique(labels[lo[0] : hi[0], lo[1] : hi[1]])

    def _drive_check(self, q: np.ndarray, st: SearchTally) -> str:
        """Why the base cannot drive from the start to q's base pose ("" if it can), with the
        target hanging, as the stance search asks it (remembered per pose: candidates often
        share their base). When no free cell the planner could join the pose to lies in a
        floor region next to the start, no plan exists: that is said without planning."""
        key = tuple(np.round(q[:3], 9))
        if key not in st.drives:
            if self._start_regions.isdisjoint(self._regions_near(self._labels, q[:2]).tolist()):
                st.drives[key] = "no free floor near the stance connects to the start"
            else:
                plan = self.planner.base.plan(self.start, q[:3], st.with_target)
                st.drives[key] = "" if plan.solved else plan.reason
        return st.drives[key]

    def _arm_check(self, q: np.ndarray, st: SearchTally) -> str:
        """The stance search's arm test: the arm clear of the chassis and its bin, and the
        pre-grasp clear of the target fruit (the arm gets there with the fruit in the way)."""
        if not self.planner.chassis_clear(q):
            return "arm touches the base or its bin"
        if not st.with_target.valid(q[None])[0]:
            return "arm touches the target fruit"
        return ""

    # -- the search --------------------------------------------------------------------------
    def reach(self, fruit: Fruit, accept: Accept | None = None, max_refused: int = 1) -> FruitReach:
        """Search for one valid stance for `fruit` (see the module docstring). With `accept`,
        a stance that passes every test is also put to it (`Accept`): one it refuses is
        counted under its reason and the search goes on, up to `max_refused` refusals (then
        the search stops, incomplete)."""
        pos = np.asarray(fruit.pos, dtype=float)
        rng = np.random.default_rng([self.seed, zlib.crc32(fruit.name.encode())])
        others = [f for f in self.hanging if f.name != fruit.name]
        self.checker = self.planner.whole_body_checker(others, None)
        st = SearchTally(
            with_target=self.planner.whole_body_checker([*others, fruit], None),
            line=self.planner.stance_tests(fruit, self.start, others).line,
        )
        axis_verdict: dict[tuple, str] = {}
        batch: list[tuple] = []
        chunk = FIRST_CHUNK
        for cand in self._candidates(fruit, rng):
            _, _, _, axis, base, _ = cand
            key = tuple(np.round(axis, 9))
            pre, contact = pregrasp_and_contact(pos, fruit.radius, axis)
            if key not in axis_verdict:
                if self._out_of_reach(pre):
                    axis_verdict[key] = "pre-grasp beyond the arm's reach from the floor"
                else:
                    axis_verdict[key] = self._cup_blocked(pre, contact, axis)
                if axis_verdict[key]:
                    st.pruned[axis_verdict[key]] += 1
            if axis_verdict[key]:
                continue
            st.candidates += 1
            if not self._seed_ok(base, pre, st):
                st.skipped += 1
                continue
            if st.ik_solves + len(batch) >= self.max_ik_solves:
                st.candidates -= 1
                st.complete = False
                break
            batch.append((*cand, pre, contact))
            if len(batch) >= chunk:
                found = self._judge(batch, st, accept, max_refused)
                if found is not None:
                    return reachable(fruit, found, st, self.robot.home_arm_q)
                if accept is not None and st.refused >= max_refused:
                    return unreachable(fruit, st)
                batch, chunk = [], min(2 * chunk, MAX_CHUNK)
        found = self._judge(batch, st, accept, max_refused)
        if found is not None:
            return reachable(fruit, found, st, self.robot.home_arm_q)
        return unreachable(fruit, st)

    def _judge(self, batch: list[tuple], st: SearchTally, accept: Accept | None = None,
               max_refused: int = 1) -> tuple | None:  # fmt: skip
        """IK for a batch of candidates at once, then the acceptance tests in candidate order
        (and `accept`, see `reach`): the first candidate that passes them all as
        (candidate, q), else None."""
        if not batch:
            return None
        st.ik_solves += len(batch)
        targets = np.array([c[6] for c in batch])
        axes = np.array([c[3] for c in batch])
        seeds = np.array([self.robot.configuration(*c[4], c[5]) for c in batch])
        qs, residual = self.batch_ik.solve(targets, axes, seeds)
        solved = residual <= IK_TOLERANCE
        st.reasons[NO_IK] += int((~solved).sum())
        # Cheap tests of check_candidate first, for the whole batch (same tests, same order).
        idx = np.flatnonzero(solved)
        on_floor = np.array([self.planner.base.base_ok(q[:2]) for q in qs[idx]], dtype=bool)
        arrive = qs[idx].copy()
        arrive[:, self.robot.arm_slice] = self.robot.home_arm_q
        free = self.checker.valid(qs[idx]) if len(idx) else np.zeros(0, bool)
        folded = self.checker.valid(arrive) if len(idx) else np.zeros(0, bool)
        st.reasons[OFF_FLOOR] += int((~on_floor).sum())
        st.reasons[IN_COLLISION] += int((on_floor & ~free).sum())
        st.reasons[FOLDED_IN_COLLISION] += int((on_floor & free & ~folded).sum())
        verified = []
        for k in idx[on_floor & free & folded]:
            _, _, _, axis, _, _, pre, _ = batch[k]
            res = self.ik.solve(IKTarget(pre, axis=axis), qs[k], mode="whole-body", n_seeds=1)
            if not res.ok:  # IKSolver has the last word on what a solution is
                st.reasons[NO_IK] += 1
                continue
            q = toward_home(self.robot, res.q)
            qkey = tuple(np.round(q, 4))
            if qkey in st.seen:  # another seed converged to a configuration already judged
                st.reasons[st.seen[qkey]] += 1
                continue
            verified.append((k, q, qkey))
        for k, q, qkey in self._line_survivors(batch, verified, st):
            level, bearing, tilt, axis, base, arm, pre, contact = batch[k]
            # The cheap tests first (remembered: check_candidate asks them again for free).
            arm_why = self._arm_check(q, st)
            drive_why = "" if arm_why else self._drive_check(q, st)
            why = f"pre-grasp: {arm_why}" if arm_why else ""
            why = why or (f"base cannot get there: {drive_why}" if drive_why else "")
            if why:
                st.seen[qkey] = reason_class(why)
                st.reasons[st.seen[qkey]] += 1
                continue
            line, why = check_candidate(
                self.ik,
                q,
                contact,
                axis,
                self.checker,
                self.planner.base.base_ok,
                lambda c: self._drive_check(c, st),
                lambda c: self._arm_check(c, st),
                st.line,
            )
            if line is None:
                st.seen[qkey] = reason_class(why)
                st.reasons[st.seen[qkey]] += 1
                continue
            if accept is not None:
                taken, why = accept(q, axis, contact)
                if taken is None:
                    st.seen[qkey] = reason_class(why)
                    st.reasons[st.seen[qkey]] += 1
                    st.refused += 1
                    if st.refused >= max_refused:
                        st.complete = False
                        return None
                    continue
                q = taken
            return batch[k], q
        return None

    def _line_survivors(self, batch: list[tuple], verified: list[tuple], st: SearchTally) -> list:
        """The verified candidates whose approach line, made by the batched `cartesian_line`,
        is made and clear of the world (the arm's spheres; check_candidate then judges the
        survivors in full): the others are counted by why not."""
        if not verified:
            return []
        starts = np.array([q for _, q, _ in verified])
        ends = np.array([batch[k][7] for k, _, _ in verified])
        axes = np.array([batch[k][3] for k, _, _ in verified])
        status, waypoints, points = self.line_ik.lines(starts, ends, axes)
        made = np.flatnonzero(status == 0)
        for r in np.flatnonzero(status != 0):
            why = LINE_IK if status[r] > 0 else LINE_JUMP
            st.seen[verified[r][2]] = why
            st.reasons[why] += 1
        if len(made):
            a = np.vstack([waypoints[r, : points[r]] for r in made])
            b = np.vstack([waypoints[r, 1 : points[r] + 1] for r in made])
            ok = self.checker.arm_vs_world.edges_valid(a, b, DEFAULT_EDGE_RESOLUTION_RAD)
            ends_at = np.cumsum(points[made])
            clear = np.array([ok[e - n : e].all() for e, n in zip(ends_at, points[made])])
            for r in made[~clear]:
                st.seen[verified[r][2]] = LINE_IN_COLLISION
                st.reasons[LINE_IN_COLLISION] += 1
            made = made[clear]
        return [verified[r] for r in made]

    def run(self, fruits: int | None = None) -> list[FruitReach]:
        """Every ripe fruit of the scene, sorted by name (the first `fruits` of them, as an
        episode with a fruit cap picks)."""
        return [self.reach(f) for f in ripe_fruit(self.scene, fruits)]


def ripe_fruit(scene: Scene, fruits: int | None = None) -> list[Fruit]:
    """The ripe fruit sorted by name, the first `fruits` of them if given (an episode's cap)."""
    out = sorted((f for f in scene.fruit if f.ripe), key=lambda f: f.name)
    return out if fruits is None else out[:fruits]
