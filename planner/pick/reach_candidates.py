"""The reachability oracle's search space, most likely first, and the geometry its ordering
and exact pruning use (see `reach_oracle`'s docstring for the levels).

May import planner, robots and scenes; never mujoco or rerun.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np

from picksim.planner.collision.environment import BOX, CAPSULE, CYLINDER, SPHERE, Environment
from picksim.planner.pick.stance import stance_candidates
from picksim.scenes.model import Fruit

AXIS_BEARINGS_DEG = tuple(np.arange(0.0, 360.0, 22.5))
AXIS_TILTS_DEG = (0.0, 25.0, -25.0, 45.0, -45.0, 60.0, -60.0, 75.0)
"""Approach tilts (positive: the cup points up, coming from below), in order of preference."""
BASE_RADII_M = (0.8, 0.65, 1.0, 0.5, 1.15, 0.4, 1.3)
BASE_SIDE_DEG = (0.0, 35.0, -35.0, 70.0, -70.0)
"""Where on the ring the base seed stands, relative to straight behind the approach."""
BASE_YAW_DEG = (0.0, 40.0, -40.0)
"""Base seed yaw relative to facing the fruit."""
LEVEL_SEEDS: tuple[tuple[tuple[float, float, float], ...], ...] = (
    ((0.8, 0.0, 0.0),),
    ((0.65, 0.0, 0.0), (1.0, 0.0, 0.0), (0.8, 35.0, 0.0), (0.8, -35.0, 0.0), (0.8, 0.0, 40.0),
     (0.8, 0.0, -40.0)),
)  # fmt: skip
"""Base seeds (radius, side, yaw) of levels 1 and 2; level 3 takes the rest of the rings."""
EXTRA_ARM_SEEDS = 64
"""Random arm seeds of level 4. Valid basins can be rare: on shelf seed 1045 (orange_0_0_1),
600 uniform arm seeds at the three back-offs of one axis gave 2 valid stances at a bearing of
112.5 deg, 1 at 90 and 0 at 101.25 and 106.9, where an episode's fast search had found one with
its random IK seed; with 4 extra seeds the oracle called the fruit unreachable, with 64 it finds
it (and the oracle's time over the scene's 16 fruit did not grow: 5.8 s with 4, 5.2 s with 64)."""
EXTRA_SEED_BASES = ((0.8, 0.0, 0.0), (0.65, 0.0, 0.0), (1.0, 0.0, 0.0))
"""Base seeds tried with the extra arm seeds (level 4)."""
CORRIDOR_M = (0.1, 0.6)
"""Axes are ordered by the clearance of the corridor from this far behind the fruit's surface."""


def _axis(bearing: float, tilt: float) -> np.ndarray:
    return np.array([np.cos(tilt) * np.cos(bearing), np.cos(tilt) * np.sin(bearing), np.sin(tilt)])


def point_distances(points: np.ndarray, env: Environment) -> np.ndarray:
    """(P, 3) world points -> (P,) signed distance to the nearest obstacle of `env` (+inf when
    there is none); the same shape formulas as the compiled checker (`sphere_collision`)."""
    points = np.atleast_2d(points)
    if len(env) == 0:
        return np.full(len(points), np.inf)
    d = points[:, None, :] - env.positions[None]
    local = np.einsum("pmj,mji->pmi", d, env.rotations)
    x, y, z = local[..., 0], local[..., 1], local[..., 2]
    s0, s1, s2 = env.sizes[:, 0], env.sizes[:, 1], env.sizes[:, 2]
    qx, qy, qz = np.abs(x) - s0, np.abs(y) - s1, np.abs(z) - s2
    box = np.sqrt(np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2)
    box += np.minimum(np.maximum(qx, np.maximum(qy, qz)), 0.0)
    sphere = np.sqrt(x * x + y * y + z * z) - s0
    dz = z - np.clip(z, -s1, s1)
    capsule = np.sqrt(x * x + y * y + dz * dz) - s0
    dr, dh = np.sqrt(x * x + y * y) - s0, np.abs(z) - s1
    cylinder = np.sqrt(np.maximum(dr, 0) ** 2 + np.maximum(dh, 0) ** 2)
    cylinder += np.minimum(np.maximum(dr, dh), 0.0)
    kinds = env.kinds[None]
    out = np.where(kinds == BOX, box, np.inf)
    out = np.where(kinds == SPHERE, sphere, out)
    out = np.where(kinds == CAPSULE, capsule, out)
    out = np.where(kinds == CYLINDER, cylinder, out)
    return out.min(axis=1)


def corridor_clearance(fruit: Fruit, axis: np.ndarray, env: Environment) -> float:
    """Clearance of the approach corridor behind the fruit along `axis` (CORRIDOR_M)."""
    s = fruit.radius + np.arange(CORRIDOR_M[0], CORRIDOR_M[1] + 1e-9, 0.05)
    return float(point_distances(np.asarray(fruit.pos) - s[:, None] * axis, env).min())


def approach_axes(
    fruit: Fruit, start_xy: np.ndarray, env: Environment
) -> list[tuple[float, float, np.ndarray]]:
    """(bearing, tilt, axis) of the grid, clearest corridor first, then by tilt preference,
    then approaching from the start's side."""
    pos = np.asarray(fruit.pos, dtype=float)
    d = pos[:2] - np.asarray(start_xy, dtype=float)
    toward = float(np.arctan2(d[1], d[0]))
    out = []
    for k, tilt in enumerate(np.radians(AXIS_TILTS_DEG)):
        for bearing in np.radians(AXIS_BEARINGS_DEG):
            axis = _axis(bearing, tilt)
            clear = round(min(corridor_clearance(fruit, axis, env), 0.2), 2)
            off = abs((bearing - toward + np.pi) % (2 * np.pi) - np.pi)
            out.append(((-clear, k, round(off, 6)), bearing, tilt, axis))
    out.sort(key=lambda c: c[0])
    return [(b, t, a) for _, b, t, a in out]


def oracle_candidates(
    fruit: Fruit,
    start_xy: np.ndarray,
    travel,
    env: Environment,
    rng: np.random.Generator,
    seeds: tuple[np.ndarray, ...],
) -> Iterator[tuple]:
    """(level, bearing, tilt, axis, base seed (x, y, yaw), arm seed), most likely first."""
    pos = np.asarray(fruit.pos, dtype=float)
    for _, axis, xy, bearing in stance_candidates(pos, np.asarray(start_xy, dtype=float), travel):
        tilt = float(np.arcsin(np.clip(axis[2], -1.0, 1.0)))
        for arm in seeds:
            yield 0, float(bearing), tilt, axis, (xy[0], xy[1], float(bearing)), arm
    axes = approach_axes(fruit, start_xy, env)
    rest = tuple(
        (r, s, y)
        for r in BASE_RADII_M
        for s in BASE_SIDE_DEG
        for y in BASE_YAW_DEG
        if not any((r, s, y) in level for level in LEVEL_SEEDS)
    )
    extra = [rng.uniform(-np.pi, np.pi, 6) for _ in range(EXTRA_ARM_SEEDS)]
    levels = (
        (1, LEVEL_SEEDS[0], seeds),
        (2, LEVEL_SEEDS[1], seeds),
        (3, rest, seeds),
        (4, EXTRA_SEED_BASES, extra),
    )
    for level, bases, arms in levels:
        for bearing, tilt, axis in axes:
            for radius, side, yaw in bases:
                at = bearing + np.radians(side)
                xy = pos[:2] - radius * np.array([np.cos(at), np.sin(at)])
                for arm in arms:
                    yield level, bearing, tilt, axis, (xy[0], xy[1], at + np.radians(yaw)), arm
