"""The mobile base against obstacles as what it is, a box, rather than as spheres.

Spheres cover a box badly: the fitted base spheres reach 14 cm past the chassis sides, which
keeps the base from standing where it physically fits next to a trunk. So whole-body validity is
composed of two parts:
- the arm's spheres (every link but `mobile_base`) against obstacles and each other;
- the chassis and bin footprint (an oriented rectangle, plus a margin) against every occupied
  floor cell in the base's height band (and any low fruit).
The arm against the chassis and bin is checked where the arm moves relative to the base, by
arm-only checkers that hold the chassis and bin as exact boxes (`pick_planner.arm_checker`).
"""

from __future__ import annotations

import itertools
import weakref

import numpy as np
from scipy.spatial import cKDTree

from picksim.planner.collision.validity import ValidityChecker
from picksim.planner.grid.occupancy import floor_occupancy
from picksim.robots import parts
from picksim.scenes.model import Fruit, Scene

BASE_BAND_M = (0.05, 0.70)
"""Heights the chassis and the bin on it occupy (with a few cm to spare)."""
FOOTPRINT_MARGIN_M = 0.03
CELL_M = 0.02
ARM_ESCAPE_DEPTH_M = 0.03
"""How far inside the planning model the arm may start an escape: about the model's own
padding (obstacles grown by 15 mm, the long links' spheres by 18 mm more), so MuJoCo has it
clear; deeper is a real collision, not a margin to leave."""
ESCAPE_SLACK_M = 0.01
"""How far past the margin a start may be and still be escaped from: the chassis stands within
a few mm of a fruit that rolled against it (MuJoCo: 0.5 mm gap; the footprint's points and
cells: 1.4 mm inside)."""


def _half_extents() -> np.ndarray:
    hx, hy = parts.BASE_GEOMS[0].size[0], parts.BASE_GEOMS[0].size[1]
    return np.array([hx, hy])


_STATIC: dict[int, tuple[weakref.ref, np.ndarray, np.ndarray]] = {}


def _static_points(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Centres and radii of the occupied cells of the scene's static obstacles in the base's
    band, rasterised once per scene (an episode builds hundreds of checkers: 21 ms each)."""
    hit = _STATIC.get(id(scene))
    if hit is not None and hit[0]() is scene:
        return hit[1], hit[2]
    grid = floor_occupancy(scene, CELL_M, BASE_BAND_M)
    cells = np.argwhere(grid.blocked)
    pts = grid.cell_to_world(cells) if len(cells) else np.zeros((0, 2))
    radii = np.full(len(pts), CELL_M * np.sqrt(2) / 2)
    pts.setflags(write=False)
    radii.setflags(write=False)
    for key in [k for k, v in _STATIC.items() if v[0]() is None]:
        del _STATIC[key]
    _STATIC[id(scene)] = (weakref.ref(scene), pts, radii)
    return pts, radii


class FootprintChecker:
    """Validity of base poses (x, y, yaw) = columns 0..2 of whole-body configurations."""

    def __init__(self, scene: Scene, hanging: list[Fruit], margin: float = FOOTPRINT_MARGIN_M):
        pts, radii = _static_points(scene)
        low = [f for f in hanging if f.pos[2] - f.radius < BASE_BAND_M[1]]
        self.low_fruit = tuple(low)
        """The fruit low enough for the chassis to hit (hanging low, or fallen)."""
        if low:
            pts = np.vstack([pts, [f.pos[:2] for f in low]])
            radii = np.concatenate([radii, [f.radius for f in low]])
        self.points, self.radii = pts, radii
        self.tree = cKDTree(pts) if len(pts) else None
        self.margin = float(margin)
        self.half = _half_extents() + margin
        self.reach = float(np.hypot(*self.half) + (radii.max() if len(radii) else 0.0))

    def _near(self, poses: np.ndarray):
        """Every (pose, occupied point within reach) pair at once: the pose index of each pair,
        the point's |x|, |y| in the pose's frame and its radius; None when there is none."""
        if self.tree is None or len(poses) == 0:
            return None
        near = self.tree.query_ball_point(poses[:, :2], self.reach)
        counts = np.fromiter((len(i) for i in near), dtype=np.int64, count=len(near))
        total = int(counts.sum())
        if total == 0:
            return None
        idx = np.fromiter(itertools.chain.from_iterable(near), dtype=np.int64, count=total)
        owner = np.repeat(np.arange(len(poses)), counts)
        c, s = np.cos(poses[:, 2])[owner], np.sin(poses[:, 2])[owner]
        d = self.points[idx] - poses[owner, :2]
        lx = np.abs(c * d[:, 0] + s * d[:, 1])
        ly = np.abs(-s * d[:, 0] + c * d[:, 1])
        return owner, lx, ly, self.radii[idx]

    def clearance_poses(self, poses: np.ndarray) -> np.ndarray:
        """poses (N, >=3): the smallest box distance from the grown rectangle at (x, y, yaw) to
        an occupied point (per point, the largest per-axis gap: negative inside, then it is how
        deep); +inf where nothing is within reach. Negative exactly where `valid_poses` is False."""
        poses = np.atleast_2d(poses)
        out = np.full(len(poses), np.inf)
        near = self._near(poses)
        if near is not None:
            owner, lx, ly, r = near
            gap = np.maximum(lx - self.half[0] - r, ly - self.half[1] - r)
            np.minimum.at(out, owner, gap)
        return out

    def valid_poses(self, poses: np.ndarray) -> np.ndarray:
        """poses (N, >=3): True where the rectangle at (x, y, yaw) touches no occupied point."""
        poses = np.atleast_2d(poses)
        out = np.ones(len(poses), dtype=bool)
        near = self._near(poses)
        if near is not None:
            owner, lx, ly, r = near
            inside = (lx < self.half[0] + r) & (ly < self.half[1] + r)
            out[owner[inside]] = False
        return out


class WholeBodyChecker:
    """Arm spheres vs world (and each other) and chassis box vs floor: both must hold."""

    def __init__(self, arm_vs_world: ValidityChecker, footprint: FootprintChecker) -> None:
        self.arm_vs_world, self.footprint = arm_vs_world, footprint

    @property
    def dof(self) -> int:
        return self.arm_vs_world.dof

    @property
    def lower(self) -> np.ndarray:
        return self.arm_vs_world.lower

    @property
    def upper(self) -> np.ndarray:
        return self.arm_vs_world.upper

    def valid(self, qs: np.ndarray) -> np.ndarray:
        qs = np.atleast_2d(qs)
        ok = self.arm_vs_world.valid(qs)
        ok[ok] = self.footprint.valid_poses(qs[ok])
        return ok

    def clearance(self, qs: np.ndarray) -> np.ndarray:
        qs = np.atleast_2d(qs)
        c = self.arm_vs_world.clearance(qs)
        return np.where(self.footprint.valid_poses(qs), c, np.minimum(c, -1e-3))

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        a, b = np.atleast_2d(a), np.atleast_2d(b)
        ok = self.arm_vs_world.edges_valid(a, b, resolution)
        todo = np.flatnonzero(ok)
        if len(todo) == 0:
            return ok
        # every base pose of every edge (endpoints included), checked in one call
        span = np.abs(b[todo, :3] - a[todo, :3]).max(axis=1)
        n = np.maximum(np.ceil(span / resolution).astype(np.int64), 1)
        owner = np.repeat(todo, n + 1)
        first = np.repeat(np.cumsum(n + 1) - (n + 1), n + 1)
        k = np.arange(len(owner)) - first
        ts = k * np.repeat(1.0 / n, n + 1)  # as np.linspace(0, 1, n + 1) has them
        ts[k == np.repeat(n, n + 1)] = 1.0
        ts = ts[:, None]
        samples = a[owner] + ts * (b[owner] - a[owner])
        ok[owner[~self.footprint.valid_poses(samples)]] = False
        return ok

    def escape_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        """a, b (N, dof) -> (N,) bool: segments that may START where the planning model calls
        the robot in collision, a little (a fruit fell against the chassis; the base stopped a
        few mm off a stance and the folded arm is inside an obstacle's margin): the chassis may
        begin up to ESCAPE_SLACK_M past its footprint margin and the arm up to
        ARM_ESCAPE_DEPTH_M inside the model; each must then move away (its clearance never
        drops) until it is clear, and stay clear. A segment that starts free is judged as
        `edges_valid` judges it."""
        a, b = np.atleast_2d(a), np.atleast_2d(b)
        ok = np.zeros(len(a), dtype=bool)
        for k in range(len(a)):
            n = max(1, int(np.ceil(np.max(np.abs(b[k] - a[k])) / resolution)))
            qs = a[k] + np.linspace(0.0, 1.0, n + 1)[:, None] * (b[k] - a[k])
            ok[k] = _moves_away(
                self.arm_vs_world.clearance(qs), ARM_ESCAPE_DEPTH_M
            ) and _moves_away(
                self.footprint.clearance_poses(qs), self.footprint.margin + ESCAPE_SLACK_M
            )
        return ok

    def contacts(self, q: np.ndarray) -> list:
        out = list(self.arm_vs_world.contacts(q))
        if not self.footprint.valid_poses(np.asarray(q)[None])[0]:
            out.append(("mobile_base", "floor obstacle (footprint)", -1e-3))
        return out


def _moves_away(clearance: np.ndarray, depth: float) -> bool:
    """Clearances along a segment: clear all along, or starting at most `depth` inside, never
    dropping until clear, then clear to the end."""
    inside = clearance < 0
    if not inside.any():
        return True
    first_clear = int(np.argmin(inside))
    return bool(
        clearance[0] > -depth
        and not inside[-1]
        and not inside[first_clear:].any()
        and np.all(np.diff(clearance[: first_clear + 1]) >= -1e-9)
    )
