"""Exact segment-versus-voxel tests for 3D occupancy grids: a compiled 3D DDA, batched.

Coordinates are in voxel units: voxel (i, j, k) is the box [i, i+1) x [j, j+1) x [k, k+1); the
outside of the grid counts as blocked. `segments_blocked` walks each segment through every voxel
it enters (Amanatides & Woo 1987) eight times, shifted by (+-m, +-m, +-m). Why eight shifted
walks: if the closed segment comes within L-inf distance m of a blocked voxel at a point p, the
shift whose sign on each axis points from p towards that voxel's centre moves p into the open
voxel, and a DDA walk visits every voxel whose interior its segment passes through. So a segment
is reported free exactly when it keeps an L-inf clearance of about m (0 < m < 1/2) from every
blocked voxel: grazing a blocked voxel's face, edge or corner counts as a collision, and no
tie-breaking at voxel edges can let a segment slip between two blocked voxels.
"""

from __future__ import annotations

import numpy as np
from numba import njit

DEFAULT_MARGIN = 1e-6
"""Default clearance (voxels) a segment must keep from blocked voxels: touching is a collision."""


@njit(cache=True)
def _walk(blocked, a, b):
    """(length of the segment inside blocked voxels or outside the grid, in voxels; any hit)."""
    nx, ny, nz = blocked.shape
    d = b - a
    length = np.sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2])
    ix = np.empty(3, np.int64)
    step = np.zeros(3, np.int64)
    tmax = np.full(3, np.inf)
    tdelta = np.full(3, np.inf)
    budget = 3
    for k in range(3):
        ix[k] = np.int64(np.floor(a[k]))
        budget += abs(np.int64(np.floor(b[k])) - ix[k])
        if d[k] > 0.0:
            step[k] = 1
            tmax[k] = (ix[k] + 1.0 - a[k]) / d[k]
            tdelta[k] = 1.0 / d[k]
        elif d[k] < 0.0:
            step[k] = -1
            tmax[k] = (a[k] - ix[k]) / -d[k]
            tdelta[k] = -1.0 / d[k]
    inside = 0.0
    hit = False
    t = 0.0
    for _ in range(budget):  # each step crosses one voxel face; the budget only guards round-off
        k = 0
        if tmax[1] < tmax[k]:
            k = 1
        if tmax[2] < tmax[k]:
            k = 2
        t_next = min(tmax[k], 1.0)
        i, j, c = ix[0], ix[1], ix[2]
        if i < 0 or j < 0 or c < 0 or i >= nx or j >= ny or c >= nz or blocked[i, j, c]:
            hit = True
            inside += (t_next - t) * length
        if tmax[k] >= 1.0:
            break
        t = tmax[k]
        ix[k] += step[k]
        tmax[k] += tdelta[k]
    return inside, hit


@njit(cache=True)
def segments_blocked(blocked, a, b, margin):
    """For segments a[n] -> b[n] (voxel units): blocked length (voxels, the largest over the
    shifted walks) and whether any shifted walk touched a blocked or outside voxel."""
    n = a.shape[0]
    inside = np.zeros(n)
    hit = np.zeros(n, np.bool_)
    shift = np.empty(3)
    for s in range(n):
        for corner in range(8):
            for k in range(3):
                shift[k] = margin if (corner >> k) & 1 else -margin
            length, touched = _walk(blocked, a[s] + shift, b[s] + shift)
            inside[s] = max(inside[s], length)
            hit[s] = hit[s] or touched
    return inside, hit
