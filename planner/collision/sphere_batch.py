"""The compiled side of `SphereChecker`: the robot + world packed into two flat arrays, and the
batch kernels over them (one configuration, a batch, a batch of edges).

Parts of the robot that never move (no active joint above them) are checked once when the model
is packed; their clearance is stored with it and every configuration inherits it.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from picksim.planner.collision.bounded_cache import BoundedCache
from picksim.planner.collision.environment import Environment
from picksim.planner.collision.sphere_collision import (
    SphereGroups,
    any_collision,
    group_spheres,
    min_distance,
    self_pairs,
)
from picksim.planner.collision.sphere_kinematics import (
    PRISMATIC,
    Chain,
    Spheres,
    joint_poses,
    place_points,
)
from picksim.planner.collision.sphere_robot import SphereRobot


def _pack(chain: Chain, groups: SphereGroups, env: Environment, margin: float, fixed: float):
    """Everything the kernels read, as one float64 and one int64 array: a compiled call then
    unboxes two arrays instead of two dozen (unboxing costs ~0.15 us per array argument).
    `fixed`: the constant clearance of the parts that never move."""
    pjoint, plocal = groups.points()
    counts = (len(chain.parents), len(pjoint), len(groups.radii), len(groups.bound_radii))
    counts += (len(groups.group_pairs), len(groups.pairs), len(env), chain.dof, groups.env_from)
    ints = (counts, chain.parents, chain.kinds, chain.q_index, pjoint, groups.group_start)
    ints += (groups.group_pairs, groups.pair_start, groups.pairs, env.kinds)
    floats = (chain.rotations, chain.translations, chain.axes, chain.q_fixed, chain.lower)
    floats += (chain.upper, plocal, groups.radii, groups.bound_radii, env.positions)
    floats += (env.rotations, env.sizes, env.reaches, (margin, fixed))
    flat = [np.ravel(x) for x in floats]
    return np.concatenate(flat).astype(float), np.concatenate([np.ravel(x) for x in ints])


@nb.njit(cache=True)
def _cut(buf, at, n):
    return buf[at : at + n], at + n


@nb.njit(cache=True)
def _unpack(f, i):
    """The tuples the kernels take, as views into `_pack`'s two arrays (same order)."""
    nj, npt, ns, ng = i[0], i[1], i[2], i[3]
    ngp, npair, nm, dof, env_from = i[4], i[5], i[6], i[7], i[8]
    parents, at = _cut(i, 9, nj)
    kinds, at = _cut(i, at, nj)
    q_index, at = _cut(i, at, nj)
    pjoint, at = _cut(i, at, npt)
    group_start, at = _cut(i, at, ng + 1)
    group_pairs, at = _cut(i, at, 2 * ngp)
    pair_start, at = _cut(i, at, ngp + 1)
    pairs, at = _cut(i, at, 2 * npair)
    env_kinds, at = _cut(i, at, nm)
    rotations, at = _cut(f, 0, 9 * nj)
    translations, at = _cut(f, at, 3 * nj)
    axes, at = _cut(f, at, 3 * nj)
    q_fixed, at = _cut(f, at, nj)
    lower, at = _cut(f, at, dof)
    upper, at = _cut(f, at, dof)
    plocal, at = _cut(f, at, 3 * npt)
    radii, at = _cut(f, at, ns)
    bound_radii, at = _cut(f, at, ng)
    positions, at = _cut(f, at, 3 * nm)
    env_rotations, at = _cut(f, at, 9 * nm)
    sizes, at = _cut(f, at, 3 * nm)
    reaches, at = _cut(f, at, nm)
    chain = (
        parents,
        rotations.reshape((nj, 3, 3)),
        translations.reshape((nj, 3)),
        axes.reshape((nj, 3)),
        kinds,
        q_index,
        q_fixed,
    )
    groups = (
        radii,
        group_start,
        bound_radii,
        group_pairs.reshape((ngp, 2)),
        pair_start,
        pairs.reshape((npair, 2)),
        env_from,
    )
    env = (
        env_kinds,
        positions.reshape((nm, 3)),
        env_rotations.reshape((nm, 3, 3)),
        sizes.reshape((nm, 3)),
        reaches,
    )
    return lower, upper, chain, pjoint, plocal.reshape((npt, 3)), groups, env, f[at], f[at + 1]


@nb.njit(cache=True, inline="always")
def _distance(qs, n, robot, scratch, best):
    """Signed distance of configuration `qs[n]`, capped at `best`; when `best` is 0 only its sign
    (0 free, -1 collision); -inf when q is not finite or outside the limits. `robot` is
    `_unpack`'s tuple, `scratch` the (rot, pos, world) buffers."""
    lower, upper, chain, pjoint, plocal, groups, env, margin, fixed = robot
    rot, pos, world = scratch
    for k in range(qs.shape[1]):
        if not (lower[k] <= qs[n, k] <= upper[k]):  # False for NaN as well
            return -np.inf
    joint_poses(qs[n], *chain, rot, pos)
    return posed_distance(robot, scratch, best)


@nb.njit(cache=True, inline="always")
def posed_distance(robot, scratch, best):
    """`_distance` once the joints are posed (scratch's rot, pos hold this configuration's
    joint frames): the spheres placed, then the distance, capped at `best` (0: only its sign)."""
    _, _, _, pjoint, plocal, groups, env, margin, fixed = robot
    rot, pos, world = scratch
    place_points(rot, pos, pjoint, plocal, world)
    if best <= 0.0:  # a yes/no question: squared distances, no square roots
        return -1.0 if fixed < 0.0 or any_collision(world, groups, env, margin) else 0.0
    return min(fixed, min_distance(world, groups, env, margin))


@nb.njit(cache=True)
def _scratch(robot):
    n_joints, n_points = len(robot[2][0]), len(robot[3])
    return np.empty((n_joints, 3, 3)), np.empty((n_joints, 3)), np.empty((n_points, 3))


@nb.njit(cache=True)
def distances(qs, f, i, best, out):
    """out[n] = `_distance` of row n (best 0: 0 free / -1 not; best inf: clearance)."""
    robot = _unpack(f, i)
    scratch = _scratch(robot)
    for n in range(len(qs)):
        out[n] = _distance(qs, n, robot, scratch, best)


@nb.njit(cache=True)
def distance_one(q, f, i):
    """0 if configuration q (dof,) is valid, negative if not."""
    robot = _unpack(f, i)
    return _distance(q.reshape((1, q.size)), 0, robot, _scratch(robot), 0.0)


@nb.njit(cache=True)
def edges(a, b, resolution, f, i, out):
    """out[e] = every sample of a[e] -> b[e] is valid; samples are visited coarse to fine
    (endpoints, midpoint, quarter points, ...) so a collision is usually found early. Returns the
    number of configurations checked."""
    robot = _unpack(f, i)
    scratch = _scratch(robot)
    q = np.empty((1, a.shape[1]))
    checked = 0
    for e in range(len(a)):
        delta = b[e] - a[e]
        span = np.max(np.abs(delta))
        out[e] = False
        if not np.isfinite(span):
            continue
        segments = max(int(np.ceil(span / resolution)), 1)
        step = 1
        while step < segments:
            step *= 2
        step //= 2
        # one call site for every sample (the kernel is inlined there): the endpoints a
        # (j = 0) and b (j = 1), then the interior coarse to fine (k = step, step + 2 step, ...)
        ok, j, k = True, 0, step
        while ok:
            if j < 2:
                for d in range(a.shape[1]):  # no temporary arrays per sample
                    q[0, d] = a[e, d] if j == 0 else b[e, d]
                j += 1
            elif step < 1:
                break
            elif k >= segments:
                step //= 2
                k = step
                continue
            else:
                t = k / segments
                for d in range(a.shape[1]):
                    q[0, d] = a[e, d] + delta[d] * t
                k += 2 * step
            checked += 1
            ok = _distance(q, 0, robot, scratch, 0.0) >= 0.0
        out[e] = ok
    return checked


def _static_joints(chain: Chain) -> np.ndarray:
    """(J,) bool: joints that never move (neither they nor an ancestor is active)."""
    static = np.zeros(len(chain.parents), bool)
    static[0] = True
    for j in range(1, len(static)):
        static[j] = chain.q_index[j] < 0 and static[chain.parents[j]]
    return static


def _fixed_clearance(chain: Chain, fixed: SphereGroups, env: Environment, margin: float) -> float:
    """The clearance of the spheres that never move (`fixed`: grouped, `_robot_parts`), to the
    obstacles and to each other, computed once here so that the kernels skip it for every
    configuration."""
    floats, ints = _pack(chain, fixed, env, margin, np.inf)
    out = np.empty(1)
    distances(
        np.clip(np.zeros((1, chain.dof)), chain.lower, chain.upper), floats, ints, np.inf, out
    )
    return float(out[0])


_PARTS: BoundedCache[tuple[np.ndarray, SphereGroups, SphereGroups]] = BoundedCache(256)


def _robot_parts(robot: SphereRobot) -> tuple[np.ndarray, SphereGroups, SphereGroups]:
    """(static joints, the groups of the spheres checked per configuration, the groups of the
    spheres that never move): what `pack_model` needs of the robot alone, not of the world.
    Memoised by content (the pick planner packs the same robot at every base pose it tries:
    grouping was half the cost of a checker): the key holds every array the parts are made
    of, so a hit is the same input."""
    chain, spheres = robot.chain, robot.spheres
    key = (
        spheres.link_names,
        *(a.tobytes() for a in (spheres.link, spheres.joint, spheres.centers, spheres.radii)),
        chain.parents.tobytes(),
        chain.q_index.tobytes(),
        robot.excluded,
    )

    def build() -> tuple[np.ndarray, SphereGroups, SphereGroups]:
        static = _static_joints(chain)
        pairs = self_pairs(spheres, robot.excluded)
        moving = ~(static[spheres.joint[pairs[:, 0]]] & static[spheres.joint[pairs[:, 1]]])
        groups = group_spheres(spheres, pairs[moving], static)
        keep = static[spheres.joint]
        fixed = Spheres(spheres.link_names, *(a[keep] for a in (spheres.link, spheres.joint)),
                        spheres.centers[keep], spheres.radii[keep])  # fmt: skip
        return static, groups, group_spheres(fixed, self_pairs(fixed, robot.excluded))

    return _PARTS.get(key, build)


def _reachable(
    chain: Chain, spheres: Spheres, static: np.ndarray, env: Environment, margin: float
) -> np.ndarray:
    """(M,) bool: obstacles that some moving sphere can reach in some configuration. Each
    moving subtree hangs from a fixed point (its first joint's origin); its spheres stay within
    the sum of the placement offsets below that point (plus slide travel) plus their own
    offset and radius. Culls, e.g., the far trees of an orchard for an arm on a parked base."""
    n = len(chain.parents)
    rot, pos = np.empty((n, 3, 3)), np.empty((n, 3))
    joint_poses(np.clip(np.zeros(chain.dof), chain.lower, chain.upper), *chain.packed(), rot, pos)
    travel = np.zeros(n)
    for j in range(1, n):
        if chain.kinds[j] == PRISMATIC:
            k = chain.q_index[j]  # |lower| + |upper| bounds the slide from any start
            travel[j] = (
                abs(chain.lower[k]) + abs(chain.upper[k]) if k >= 0 else abs(chain.q_fixed[j])
            )
    root, reach = np.arange(n), travel.copy()
    for j in range(1, n):
        p = chain.parents[j]
        if not static[j] and not static[p]:
            root[j] = root[p]
            reach[j] = reach[p] + np.linalg.norm(chain.translations[j]) + travel[j]
    keep = np.zeros(len(env), bool)
    moving = ~static[spheres.joint]
    sphere_reach = reach[spheres.joint] + np.linalg.norm(spheres.centers, axis=1) + spheres.radii
    for a in np.unique(root[spheres.joint[moving]]):
        mine = moving & (root[spheres.joint] == a)
        gap = np.linalg.norm(env.positions - pos[a], axis=1) - env.reaches
        keep |= gap < sphere_reach[mine].max() + margin
    return keep


def pack_model(
    robot: SphereRobot, env: Environment, margin: float
) -> tuple[SphereGroups, Environment, np.ndarray, np.ndarray]:
    """Groups, the obstacles the moving spheres can reach, and the two flat arrays the kernels
    take, for `robot` among `env`'s obstacles."""
    chain, spheres = robot.chain, robot.spheres
    static, groups, fixed_groups = _robot_parts(robot)
    fixed = _fixed_clearance(chain, fixed_groups, env, margin)
    near = env.subset(_reachable(chain, spheres, static, env, margin))
    return groups, near, *_pack(chain, groups, near, margin, fixed)
