"""Compiled checks over every sphere model of a packed checker (`sphere_checker.packed_models`:
a `SphereChecker`, or an `AllOf` of several): one configuration, the interior of an edge.

For compiled planner stages that check configurations one at a time (the lattice search,
tightening's pulls): a configuration is valid when it is valid in every model.

An edge is valid when every sample of it (`resolution` apart) is. Along a base drive (the
whole robot moved rigidly: the base's joints only) most samples are far from contact, and a
sample's clearance proves its neighbours valid without posing them: no point of a model moves
faster along the edge than the sum over the joints of each one's travel times its longest
lever arm (`_rates`), so a sample with clearance c proves every sample within c of motion.
Those are skipped; the others are checked as before, in the same order, and the verdict is
the one of checking every sample (a sample is skipped only if the clearance, less ROUNDING_M,
proves it free; `tests/planner/collision/test_sphere_models.py`). Replaying the 4446 edge
calls of orchard 10041's episode: base drives at 0.01 m 0.60 -> 0.16 s, all calls 2.99 ->
2.55 s, the same 80408 verdicts. Along arm motions the lever arms are long and a clearance of
a few cm proves a sample or two: the skipping cost more than it saved there (0.61 -> 0.75 s
for the timed arm motions' checks), so it is left to rigid motions.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from picksim.planner.collision.sphere_batch import _distance, _scratch, _unpack, posed_distance
from picksim.planner.collision.sphere_collision import any_collision, capped_distances
from picksim.planner.collision.sphere_kinematics import PRISMATIC, joint_poses, place_points

ADVANCE_FROM_SEGMENTS = 16
"""Edges of fewer samples are checked sample by sample (the clearance costs more than a
yes/no check; on a short edge it has little to skip)..."""
ADVANCE_BELOW_M = 0.03
"""...and so are edges along which a point may move more than this from one sample to the
next (a turn with the arm reaching out), and any that moves the arm relative to the base."""
ROUNDING_M = 1e-9
"""Taken off every clearance before it proves a neighbour free."""


@nb.njit(cache=True)
def _same_chain(floats, ints, foffs, ioffs, m):
    """Whether model m has model 0's joint limits and kinematic chain (then the joint frames
    of one configuration posed for model 0 serve model m): the chain is the head of both
    packed arrays (`sphere_batch._pack`: floats rotations, translations, axes, q_fixed, lower,
    upper; ints 9 counts, then parents, kinds, q_index), compared element by element."""
    f0, fm, i0, im = foffs[0], foffs[m], ioffs[0], ioffs[m]
    nj, dof = ints[i0], ints[i0 + 7]
    if ints[im] != nj or ints[im + 7] != dof:
        return False
    for k in range(16 * nj + 2 * dof):
        if floats[f0 + k] != floats[fm + k]:
            return False
    for k in range(9, 9 + 3 * nj):
        if ints[i0 + k] != ints[im + k]:
            return False
    return True


@nb.njit(cache=True)
def models(floats, ints, foffs, ioffs):
    """The unpacked models and the scratch the checks below take: a buffer for each model
    and which models share the first one's chain (they share its joint-frame buffers too:
    one configuration's joints are posed once, `valid_all`)."""
    robots = [_unpack(floats[foffs[0] : foffs[1]], ints[ioffs[0] : ioffs[1]])]
    buffers = [_scratch(robots[0])]
    for m in range(1, len(foffs) - 1):
        robots.append(_unpack(floats[foffs[m] : foffs[m + 1]], ints[ioffs[m] : ioffs[m + 1]]))
        buffers.append(_scratch(robots[m]))
    shared = np.zeros(len(robots), np.bool_)
    for m in range(1, len(robots)):
        shared[m] = _same_chain(floats, ints, foffs, ioffs, m)
        if shared[m]:
            buffers[m] = (buffers[0][0], buffers[0][1], buffers[m][2])
    dof = len(robots[0][0])
    rates = np.zeros((len(robots), 2, dof))
    for m in range(len(robots)):
        rates[m] = _rates(robots[m], dof)
    return robots, (buffers, shared, rates)


@nb.njit(cache=True)
def _rates(robot, dof):
    """(2, dof): per configuration column, how fast any point of the model can move (row 0) and
    how fast the distance between two of its points can change (row 1), per unit that column
    moves. A revolute joint moves a point at most by its lever arm, bounded by the lengths of
    the links between them (the placements' translations, a prismatic joint's travel, the
    point's offset); a prismatic joint moves what it carries at unit speed. A joint that
    carries every point moves them rigidly: their distances do not change."""
    lower, upper, chain, pjoint, plocal, groups, _, _, _ = robot
    parents, _, translations, _, kinds, q_index, q_fixed = chain
    out = np.zeros((2, dof))
    carried = np.zeros(len(parents), np.int64)
    for p in range(len(pjoint)):
        arm = np.sqrt(plocal[p, 0] ** 2 + plocal[p, 1] ** 2 + plocal[p, 2] ** 2)
        k = pjoint[p]
        while k > 0:
            carried[k] += 1
            c = q_index[k]
            travel = 0.0
            if kinds[k] == PRISMATIC:
                if c >= 0:
                    out[0, c] = max(out[0, c], 1.0)
                    travel = max(abs(lower[c]), abs(upper[c]))
                else:
                    travel = abs(q_fixed[k])
            elif c >= 0:
                out[0, c] = max(out[0, c], arm)
            t = translations[k]
            arm += np.sqrt(t[0] ** 2 + t[1] ** 2 + t[2] ** 2) + travel
            k = parents[k]
    if len(groups[5]) > 0:  # self pairs
        for k in range(1, len(parents)):
            c = q_index[k]
            if c >= 0 and carried[k] < len(pjoint):
                out[1, c] = max(out[1, c], 2.0 * out[0, c])
    return out


@nb.njit(cache=True)
def valid_all(q, robots, scratch):
    """q (1, dof) valid in every model. The first model poses the joints (or rejects q); a
    model that shares its chain takes those frames as they are."""
    buffers, shared, _ = scratch
    for m in range(len(robots)):
        if shared[m]:
            d = posed_distance(robots[m], buffers[m], 0.0)
        else:
            d = _distance(q, 0, robots[m], buffers[m], 0.0)
        if d < 0.0:
            return False
    return True


@nb.njit(cache=True)
def edge_samples(a, b, resolution):
    """The configurations an edge check of a -> b is asked about (endpoints included, as
    `CountingChecker` counts them; `edge_interior_ok` evaluates only the interior ones)."""
    span = 0.0
    for d in range(len(a)):
        span = max(span, abs(b[d] - a[d]))
    return np.int64(np.ceil(span / resolution)) + 1


@nb.njit(cache=True)
def _coarsest_step(segments):
    """The first stride of the coarse-to-fine visit of samples 1..segments-1: the largest
    power of two below `segments` (then half of it, and so on down to 1)."""
    step = 1
    while step < segments:
        step *= 2
    return step // 2


@nb.njit(cache=True)
def _place_sample(a, b, k, segments, q):
    """q[0] = sample k of `segments` along a -> b."""
    t = k / segments
    for d in range(len(a)):
        q[0, d] = a[d] + (b[d] - a[d]) * t


@nb.njit(cache=True)
def edge_interior_ok(a, b, resolution, robots, scratch, q):
    """Every interior sample of a -> b (`resolution` apart in max-norm) valid, coarse to fine
    as `sphere_batch.edges` visits them (on a long edge, skipping the samples a clearance
    proves valid). The endpoints are not checked: the caller knows them valid (an edge check
    is then the endpoints' validity and this). `q` (1, dof): scratch."""
    span = 0.0
    for d in range(len(a)):
        span = max(span, abs(b[d] - a[d]))
    if not np.isfinite(span):
        return False
    segments = max(np.int64(np.ceil(span / resolution)), 1)
    if segments >= ADVANCE_FROM_SEGMENTS:
        speeds = _edge_speeds(a, b, scratch[2])
        if np.max(speeds[:, 1]) == 0.0 and np.max(speeds[:, 0]) <= ADVANCE_BELOW_M * segments:
            return _advancing_interior_ok(a, b, segments, robots, scratch, q, speeds)
    step = _coarsest_step(segments)
    while step >= 1:
        for k in range(step, segments, 2 * step):
            _place_sample(a, b, k, segments, q)
            if not valid_all(q, robots, scratch):
                return False
        step //= 2
    return True


@nb.njit(cache=True)
def _advancing_interior_ok(a, b, segments, robots, scratch, q, speeds):
    """`edge_interior_ok` visiting the same samples in the same order but for those the
    clearance of one checked before proves valid."""
    proven = np.zeros(segments + 1, np.bool_)
    step = _coarsest_step(segments)
    while step >= 1:
        for k in range(step, segments, 2 * step):
            if proven[k]:
                continue
            _place_sample(a, b, k, segments, q)
            free = _free_samples(q, robots, scratch, speeds, segments, step)
            if free < 0.0:
                return False
            _prove(k, free, proven)
        step //= 2
    return True


@nb.njit(cache=True)
def _edge_speeds(a, b, rates):
    """(models, 2): how far any point of each model moves over the whole edge a -> b, and how
    much a distance between two of its points can change (bounds, from `_rates`)."""
    out = np.zeros((rates.shape[0], 2))
    for m in range(rates.shape[0]):
        for d in range(len(a)):
            step = abs(b[d] - a[d])
            out[m, 0] += step * rates[m, 0, d]
            out[m, 1] += step * rates[m, 1, d]
    return out


@nb.njit(cache=True)
def _free_samples(q, robots, scratch, speeds, segments, limit):
    """-1 if q is not valid in every model (`valid_all`'s verdict), else how many samples
    either side of it its clearance proves valid (as a float), up to `limit` (the clearance
    is computed only that far: the nearer the cap, the fewer obstacles it looks at)."""
    buffers, shared, _ = scratch
    reach = np.inf
    for m in range(len(robots)):
        robot, buffer = robots[m], buffers[m]
        if not shared[m]:
            lower, upper = robot[0], robot[1]
            for k in range(q.shape[1]):
                if not (lower[k] <= q[0, k] <= upper[k]):
                    return -1.0
            joint_poses(q[0], *robot[2], buffer[0], buffer[1])
        rot, pos, world = buffer
        place_points(rot, pos, robot[3], robot[4], world)
        groups, env, margin, fixed = robot[5], robot[6], robot[7], robot[8]
        if fixed < 0.0 or any_collision(world, groups, env, margin):
            return -1.0
        move, part = speeds[m, 0], speeds[m, 1]
        cap = (limit + 1.0) / segments
        d_obstacles, d_self = capped_distances(world, groups, env, margin, move * cap, part * cap)
        if move > 0.0:
            reach = min(reach, (d_obstacles - ROUNDING_M) / move * segments)
        if part > 0.0:
            reach = min(reach, (d_self - ROUNDING_M) / part * segments)
    return max(reach, 0.0)


@nb.njit(cache=True)
def _prove(k, free, proven):
    """Mark the samples within `free` of sample k (strictly) proven valid."""
    if free < 1.0:
        return
    n = len(proven) - 1
    reach = np.int64(min(free, 2.0 * n))
    if reach == free:
        reach -= 1
    for m in range(max(k - reach, 0), min(k + reach, n) + 1):
        proven[m] = True


@nb.njit(cache=True)
def valid_rows(qs, floats, ints, foffs, ioffs, out):
    """out[n] = row n of qs (N, dof) is valid in every model."""
    robots, scratch = models(floats, ints, foffs, ioffs)
    for n in range(len(qs)):
        out[n] = valid_all(qs[n : n + 1], robots, scratch)


@nb.njit(cache=True)
def edges_all(a, b, resolution, floats, ints, foffs, ioffs, out):
    """out[e] = every sample of a[e] -> b[e] (`resolution` apart in max-norm, endpoints
    included) is valid in every model: the verdict of `AllOf.edges_valid` over the models'
    `SphereChecker`s, in one call (the endpoints first, then the interior coarse to fine)."""
    robots, scratch = models(floats, ints, foffs, ioffs)
    q = np.empty((1, a.shape[1]))
    for e in range(len(a)):
        out[e] = False
        for d in range(a.shape[1]):
            q[0, d] = a[e, d]
        if not valid_all(q, robots, scratch):
            continue
        for d in range(a.shape[1]):
            q[0, d] = b[e, d]
        if not valid_all(q, robots, scratch):
            continue
        out[e] = edge_interior_ok(a[e], b[e], resolution, robots, scratch, q)
