"""Closed triangle meshes for the sphere fit: cells by bisection, volume, inside test (winding
number) and random surface points.

Triangles are bisected at their longest edge until no edge exceeds a given length (the fit uses
`CELL_M`): a long thin triangle would otherwise bulge out of the spheres between its vertices.
"""

from __future__ import annotations

import numpy as np


def bisect_triangles(triangles: np.ndarray, max_edge: float) -> np.ndarray:
    """Split triangles at the midpoint of their longest edge until every edge is <= max_edge."""
    done = []
    while len(triangles):
        edges = np.linalg.norm(triangles - np.roll(triangles, -1, axis=1), axis=2)
        longest = np.argmax(edges, axis=1)
        small = edges.max(axis=1) <= max_edge
        done.append(triangles[small])
        big, k = triangles[~small], longest[~small]
        # rotate corners so the longest edge is corner 0 -> corner 1
        rolled = np.take_along_axis(big, ((np.arange(3) + k[:, None]) % 3)[:, :, None], axis=1)
        a, b, c = rolled[:, 0], rolled[:, 1], rolled[:, 2]
        mid = (a + b) / 2
        triangles = np.concatenate([np.stack([a, mid, c], 1), np.stack([mid, b, c], 1)])
    return np.concatenate(done)


def signed_volume(triangles: np.ndarray) -> float:
    """Volume of a closed, outward-wound mesh: the sum of its signed tetrahedra to the origin."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def winding_number(q: np.ndarray, triangles: np.ndarray, chunk: int = 2000) -> np.ndarray:
    """Generalised winding number of points q (n, 3) w.r.t. a closed triangle mesh."""
    out = np.empty(len(q))
    for s in range(0, len(q), chunk):
        v = triangles[None] - q[s : s + chunk, None, None]  # (n, t, 3, 3)
        a, b, c = v[:, :, 0], v[:, :, 1], v[:, :, 2]
        la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
        det = np.einsum("ntk,ntk->nt", a, np.cross(b, c))
        den = (
            la * lb * lc
            + np.einsum("ntk,ntk->nt", a, b) * lc
            + np.einsum("ntk,ntk->nt", b, c) * la
            + np.einsum("ntk,ntk->nt", c, a) * lb
        )
        out[s : s + chunk] = np.arctan2(det, den).sum(axis=1) / (2 * np.pi)
    return out


def sample_triangles(triangles: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform random points on a triangle mesh (area-weighted)."""
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    areas = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    pick = rng.choice(len(triangles), n, p=areas / areas.sum())
    u, v = rng.random((2, n))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    return a[pick] + u[:, None] * (b - a)[pick] + v[:, None] * (c - a)[pick]
