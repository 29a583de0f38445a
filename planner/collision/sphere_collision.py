"""Exact signed distances between collision spheres and obstacles or each other, compiled.

A sphere against a convex shape is exact: its signed distance is the centre's signed distance
to the shape minus the radius. Spheres are grouped (a few neighbours on one joint); a group's
bounding sphere is tested first (against an obstacle's bounding sphere, then the obstacle), and
only groups whose bound comes closer than the best distance so far (`min_distance`) or than
contact (`any_collision`: squared distances, no square roots) are tested sphere by sphere.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numba as nb
import numpy as np

from picksim.planner.collision.environment import BOX, CAPSULE, CYLINDER, SPHERE
from picksim.planner.collision.sphere_kinematics import Spheres


@dataclass(frozen=True)
class SphereGroups:
    """Spheres sorted into groups (a few spheres on one joint) with bounding spheres, plus the
    self pairs.

    Points to pose: the S spheres (`joint`, `centers`), then the G bounds (`bound_joint`,
    `bound_centers`). Group g holds spheres `group_start[g]:group_start[g + 1]`. Self pair rows
    `pair_start[k]:pair_start[k + 1]` of `pairs` are the sphere pairs of groups `group_pairs[k]`.
    Groups before `env_from` never move (no active joint above them): their distances to the
    obstacles are constant and left to the caller.
    """

    order: np.ndarray
    joint: np.ndarray
    centers: np.ndarray
    radii: np.ndarray
    group_start: np.ndarray
    bound_joint: np.ndarray
    bound_centers: np.ndarray
    bound_radii: np.ndarray
    group_pairs: np.ndarray
    pair_start: np.ndarray
    pairs: np.ndarray
    env_from: int

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """(joint, local position) of every point FK must place: spheres then bounds."""
        joint = np.concatenate([self.joint, self.bound_joint])
        return joint, np.ascontiguousarray(np.concatenate([self.centers, self.bound_centers]))


def self_pairs(spheres: Spheres, excluded: Collection[frozenset[str]]) -> np.ndarray:
    """(P, 2) sphere index pairs i < j checked for self-collision: on different joints (spheres on
    one joint never move relative to each other) and whose links are not an excluded pair."""
    names = spheres.link_names
    banned = np.array([[frozenset((a, b)) in excluded for b in names] for a in names], bool)
    i, j = np.triu_indices(len(spheres), k=1)
    keep = (spheres.joint[i] != spheres.joint[j]) & ~banned[spheres.link[i], spheres.link[j]]
    return np.stack([i[keep], j[keep]], axis=1).astype(np.int64)


def _clusters(centers: np.ndarray, idx: np.ndarray, max_size: int) -> list[np.ndarray]:
    """Split sphere indices at the median of their widest axis until each part is small."""
    if len(idx) <= max_size:
        return [idx]
    c = centers[idx]
    idx = idx[np.argsort(c[:, np.argmax(np.ptp(c, axis=0))], kind="stable")]
    half = len(idx) // 2
    return _clusters(centers, idx[:half], max_size) + _clusters(centers, idx[half:], max_size)


def group_spheres(
    spheres: Spheres, pairs: np.ndarray, static: np.ndarray | None = None, max_group: int = 6
) -> SphereGroups:
    """Cluster each joint's spheres into groups of at most `max_group`, bound each group, sort
    spheres by group (the joints flagged in `static` (J,) first) and bucket `pairs` by group.
    6 did the least work on the MBM UR5 (bound + sphere tests per free configuration: 195, vs
    279 with one group per joint and 217 with 4)."""
    joints = np.unique(spheres.joint)
    fixed = np.zeros(len(joints), bool) if static is None else static[joints]
    joints = np.concatenate([joints[fixed], joints[~fixed]])
    clusters = [
        part
        for j in joints
        for part in _clusters(spheres.centers, np.flatnonzero(spheres.joint == j), max_group)
    ]
    order = np.concatenate(clusters) if clusters else np.zeros(0, np.int64)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    joint, centers, radii = spheres.joint[order], spheres.centers[order], spheres.radii[order]
    group_start = np.cumsum([0] + [len(c) for c in clusters]).astype(np.int64)
    bounds_c, bounds_r = [], []
    for g in range(len(clusters)):
        c, r = (
            centers[group_start[g] : group_start[g + 1]],
            radii[group_start[g] : group_start[g + 1]],
        )
        mid = 0.5 * ((c - r[:, None]).min(0) + (c + r[:, None]).max(0))
        bounds_c.append(mid)
        bounds_r.append(np.max(np.linalg.norm(c - mid, axis=1) + r))
    group_of = np.repeat(np.arange(len(clusters)), np.diff(group_start))
    sorted_pairs = np.sort(rank[pairs], axis=1) if len(pairs) else np.zeros((0, 2), np.int64)
    keys = group_of[sorted_pairs]
    by_key = np.lexsort((sorted_pairs[:, 1], sorted_pairs[:, 0], keys[:, 1], keys[:, 0]))
    sorted_pairs, keys = sorted_pairs[by_key], keys[by_key]
    group_pairs, pair_start = np.unique(keys, axis=0, return_index=True)
    return SphereGroups(
        order=order,
        joint=joint,
        centers=np.ascontiguousarray(centers),
        radii=radii,
        group_start=group_start,
        bound_joint=joint[group_start[:-1]].astype(np.int64),
        bound_centers=np.array(bounds_c).reshape(-1, 3),
        bound_radii=np.array(bounds_r),
        group_pairs=group_pairs.reshape(-1, 2).astype(np.int64),
        pair_start=np.append(pair_start, len(sorted_pairs)).astype(np.int64),
        pairs=np.ascontiguousarray(sorted_pairs, dtype=np.int64),
        env_from=int(np.isin(joint[group_start[:-1]], joints[: fixed.sum()]).sum()),
    )


@nb.njit(cache=True)
def local_distance(x, y, z, kind, s0, s1, s2):
    """Signed distance from a point (x, y, z) in a shape's frame to the shape's surface
    (sizes s0, s1, s2 as in `picksim.planner.collision.environment`)."""
    if kind == BOX:
        qx, qy, qz = abs(x) - s0, abs(y) - s1, abs(z) - s2
        out = np.sqrt(max(qx, 0.0) ** 2 + max(qy, 0.0) ** 2 + max(qz, 0.0) ** 2)
        return out + min(max(qx, max(qy, qz)), 0.0)
    if kind == SPHERE:
        return np.sqrt(x * x + y * y + z * z) - s0
    if kind == CAPSULE:
        dz = z - min(max(z, -s1), s1)
        return np.sqrt(x * x + y * y + dz * dz) - s0
    if kind == CYLINDER:
        dr, dz = np.sqrt(x * x + y * y) - s0, abs(z) - s1
        return np.sqrt(max(dr, 0.0) ** 2 + max(dz, 0.0) ** 2) + min(max(dr, dz), 0.0)
    return np.inf


@nb.njit(cache=True)
def obstacle_distance(world, i, m, kinds, positions, rotations, sizes):
    """Signed distance from world point `world[i]` to obstacle m (plain indexing, no views)."""
    x, y, z = _local_point(world, i, m, positions, rotations)
    return local_distance(x, y, z, kinds[m], sizes[m, 0], sizes[m, 1], sizes[m, 2])


@nb.njit(cache=True)
def _local_point(world, i, m, positions, rotations):
    """World point `world[i]` in obstacle m's frame (rotations are world-from-local)."""
    dx = world[i, 0] - positions[m, 0]
    dy = world[i, 1] - positions[m, 1]
    dz = world[i, 2] - positions[m, 2]
    x = rotations[m, 0, 0] * dx + rotations[m, 1, 0] * dy + rotations[m, 2, 0] * dz
    y = rotations[m, 0, 1] * dx + rotations[m, 1, 1] * dy + rotations[m, 2, 1] * dz
    z = rotations[m, 0, 2] * dx + rotations[m, 1, 2] * dy + rotations[m, 2, 2] * dz
    return x, y, z


@nb.njit(cache=True)
def local_hit(x, y, z, kind, s0, s1, s2, reach):
    """Whether a point's signed distance to a shape is below `reach` (> 0), without the square
    roots of `local_distance` except on a cylinder's rim."""
    if kind == BOX:
        qx, qy, qz = max(abs(x) - s0, 0.0), max(abs(y) - s1, 0.0), max(abs(z) - s2, 0.0)
        return qx * qx + qy * qy + qz * qz < reach * reach
    if kind == SPHERE:
        return x * x + y * y + z * z < (s0 + reach) ** 2
    if kind == CAPSULE:
        dz = z - min(max(z, -s1), s1)
        return x * x + y * y + dz * dz < (s0 + reach) ** 2
    if kind == CYLINDER:
        rho2, dz = x * x + y * y, abs(z) - s1
        if dz <= 0.0:
            return rho2 < (s0 + reach) ** 2
        if rho2 <= s0 * s0:
            return dz < reach
        dr = np.sqrt(rho2) - s0
        return dr * dr + dz * dz < reach * reach
    return False


@nb.njit(cache=True)
def obstacle_hit(world, i, m, kinds, positions, rotations, sizes, reach):
    x, y, z = _local_point(world, i, m, positions, rotations)
    return local_hit(x, y, z, kinds[m], sizes[m, 0], sizes[m, 1], sizes[m, 2], reach)


@nb.njit(cache=True)
def _far(world, i, positions, m, reach):
    """Whether world point i is at least `reach` from obstacle m's centre."""
    d0, d1 = world[i, 0] - positions[m, 0], world[i, 1] - positions[m, 1]
    d2 = world[i, 2] - positions[m, 2]
    return d0 * d0 + d1 * d1 + d2 * d2 >= reach * reach and reach > 0.0


@nb.njit(cache=True)
def _close(world, i, j, reach):
    d0, d1, d2 = world[i, 0] - world[j, 0], world[i, 1] - world[j, 1], world[i, 2] - world[j, 2]
    return d0 * d0 + d1 * d1 + d2 * d2 < reach * reach


@nb.njit(cache=True)
def any_collision(world, groups, env, margin):
    """Whether any sphere (centres in `world`, bounds after them) comes closer than `margin` to
    an obstacle or to a sphere it is paired with; the boolean twin of `min_distance`. Groups
    before `env_from` are not tested against obstacles."""
    radii, group_start, bound_radii, group_pairs, pair_start, pairs, env_from = groups
    kinds, positions, rotations, sizes, reaches = env
    n_spheres = len(radii)
    for k in range(len(group_pairs)):
        ga, gb = group_pairs[k, 0], group_pairs[k, 1]
        if not _close(
            world, n_spheres + ga, n_spheres + gb, bound_radii[ga] + bound_radii[gb] + margin
        ):
            continue
        for p in range(pair_start[k], pair_start[k + 1]):
            i, j = pairs[p, 0], pairs[p, 1]
            if _close(world, i, j, radii[i] + radii[j] + margin):
                return True
    for g in range(env_from, len(bound_radii)):
        b = n_spheres + g
        reach = bound_radii[g] + margin
        for m in range(len(kinds)):
            if _far(world, b, positions, m, reach + reaches[m]):  # bounding spheres apart
                continue
            if not obstacle_hit(world, b, m, kinds, positions, rotations, sizes, reach):
                continue
            for s in range(group_start[g], group_start[g + 1]):
                if obstacle_hit(world, s, m, kinds, positions, rotations, sizes, radii[s] + margin):
                    return True
    return False


@nb.njit(cache=True)
def _gap(world, i, j):
    d0, d1, d2 = world[i, 0] - world[j, 0], world[i, 1] - world[j, 1], world[i, 2] - world[j, 2]
    return np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)


@nb.njit(cache=True)
def _obstacle_distance_below(world, groups, env, margin, best):
    """The smallest signed distance (minus `margin`) between the posed spheres and the
    obstacles, or `best` where none is smaller; what is farther than `best` is not looked at."""
    radii, group_start, bound_radii, _, _, _, env_from = groups
    kinds, positions, rotations, sizes, reaches = env
    n_spheres = len(radii)
    for g in range(env_from, len(bound_radii)):
        for m in range(len(kinds)):
            if _far(
                world, n_spheres + g, positions, m, best + bound_radii[g] + reaches[m] + margin
            ):
                continue
            d = obstacle_distance(world, n_spheres + g, m, kinds, positions, rotations, sizes)
            if d - bound_radii[g] - margin >= best:
                continue
            for s in range(group_start[g], group_start[g + 1]):
                d = obstacle_distance(world, s, m, kinds, positions, rotations, sizes)
                d -= radii[s] + margin
                best = min(best, d)
    return best


@nb.njit(cache=True)
def _self_distance_below(world, groups, margin, best):
    """`_obstacle_distance_below` for the self pairs."""
    radii, _, bound_radii, group_pairs, pair_start, pairs, _ = groups
    n_spheres = len(radii)
    for k in range(len(group_pairs)):
        ga, gb = group_pairs[k, 0], group_pairs[k, 1]
        d = _gap(world, n_spheres + ga, n_spheres + gb) - bound_radii[ga] - bound_radii[gb]
        if d - margin >= best:
            continue
        for p in range(pair_start[k], pair_start[k + 1]):
            i, j = pairs[p, 0], pairs[p, 1]
            d = _gap(world, i, j) - radii[i] - radii[j] - margin
            best = min(best, d)
    return best


@nb.njit(cache=True)
def min_distance(world, groups, env, margin):
    """Smallest signed distance (minus `margin`) between posed spheres (`world`: S sphere centres
    then G bound centres) and obstacles (groups from `env_from` on) or self pairs; +inf if there
    are none."""
    best = _obstacle_distance_below(world, groups, env, margin, np.inf)
    return _self_distance_below(world, groups, margin, best)


@nb.njit(cache=True)
def capped_distances(world, groups, env, margin, cap_obstacles, cap_self):
    """`min_distance`'s two parts, each capped: the smallest signed distance to an obstacle
    and to a self pair, or the cap where none is smaller; what is farther than its cap is not
    looked at. (The edge checks' conservative advancement asks how far a configuration is from
    contact only up to what would let it skip the samples left.)"""
    return (_obstacle_distance_below(world, groups, env, margin, cap_obstacles),
            _self_distance_below(world, groups, margin, cap_self))  # fmt: skip
