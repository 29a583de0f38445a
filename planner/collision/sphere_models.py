"""Compiled checks over every sphere model of a packed checker (`sphere_checker.packed_models`:
a `SphereChecker`, or an `AllOf` of several): one configuration, the interior of an edge.

For compiled planner stages that check configurations one at a time (the lattice search,
tightening's pulls): a configuration is valid when it is valid in every model.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from picksim.planner.collision.sphere_batch import _distance, _scratch, _unpack, posed_distance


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
    return robots, (buffers, shared)


@nb.njit(cache=True)
def valid_all(q, robots, scratch):
    """q (1, dof) valid in every model. The first model poses the joints (or rejects q); a
    model that shares its chain takes those frames as they are."""
    buffers, shared = scratch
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
def edge_interior_ok(a, b, resolution, robots, scratch, q):
    """Every interior sample of a -> b (`resolution` apart in max-norm) valid, coarse to fine
    as `sphere_batch.edges` visits them. The endpoints are not checked: the caller knows them
    valid (an edge check is then the endpoints' validity and this). `q` (1, dof): scratch."""
    span = 0.0
    for d in range(len(a)):
        span = max(span, abs(b[d] - a[d]))
    if not np.isfinite(span):
        return False
    segments = max(np.int64(np.ceil(span / resolution)), 1)
    step = 1
    while step < segments:
        step *= 2
    step //= 2
    while step >= 1:
        for k in range(step, segments, 2 * step):
            t = k / segments
            for d in range(len(a)):
                q[0, d] = a[d] + (b[d] - a[d]) * t
            if not valid_all(q, robots, scratch):
                return False
        step //= 2
    return True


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
