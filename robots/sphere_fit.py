"""The sphere fit itself: a few spheres that together hold every cell of a link's surface, with
as little union volume (the quantity that makes a model loose) as a seeded search finds.

Per link with `count` spheres, `RESTARTS` times from seeded starts:
1. Start centres: k-means++ on grid points inside the solid, so centres start in the body, not
   on its skin.
2. Minimax Lloyd: give every cell to the sphere it fits in with most slack (farthest corner minus
   radius), move each sphere to the minimum enclosing ball of its cells' corners; repeat.
3. Hill climb on the union volume: move one centre at a time, by a Gaussian step or a jump to a
   random interior point; after each move the cells are re-dealt (each to the sphere it fits in
   with most slack, radii shrunk to their farthest cell), so every candidate covers all cells;
   keep the move if the union volume drops. The union volume is estimated from the divergence
   theorem (V = 1/3 of the flux of x through the union's boundary), sampled at
   `BOUNDARY_DIRECTIONS` fixed directions on each sphere.
The fit with the least union volume wins. `rounded_spheres` then rounds centres to 1 um and
rounds radii up to 1 um after adding `RADIUS_MARGIN_M`, which exceeds the centre rounding, so
coverage survives.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from scipy.cluster.vq import kmeans2
from scipy.optimize import minimize
from scipy.spatial import ConvexHull, QhullError

from picksim.robots.sphere_fit_settings import (
    BOUNDARY_DIRECTIONS,
    CLIMB_STEPS,
    COVER_ROUNDS,
    JUMP_PROBABILITY,
    LLOYD_ITERATIONS,
    RADIUS_MARGIN_M,
    RESTARTS,
    ROUND_DECIMALS,
)
from picksim.robots.sphere_fit_surface import LinkSurface, interior_points


class Spheres(NamedTuple):
    """Balls in a link's frame."""

    centers: np.ndarray  # (k, 3)
    radii: np.ndarray  # (k,)


def fit_link(surface: LinkSurface, count: int, rng: np.random.Generator) -> Spheres:
    """Spheres covering every cell of `surface`: the best of `RESTARTS` Lloyd + climb fits."""
    interior = interior_points(surface)
    fits = []
    for _ in range(RESTARTS):
        centers, labels = _lloyd(surface, kmeans2(interior, count, minit="++", seed=rng)[0])
        fits.append(_climb(surface, centers, labels, interior, rng))
    centers, radii = min(fits, key=lambda fit: _boundary_volume(*fit, SPHERE_DIRECTIONS))
    used = radii > 0
    return Spheres(centers[used], radii[used])


def rounded_spheres(spheres: Spheres) -> Spheres:
    """Centres rounded to 1 um; radii grown by the margin (> the centre shift) and rounded up."""
    scale = 10**ROUND_DECIMALS
    radii = np.ceil((spheres.radii + RADIUS_MARGIN_M) * scale) / scale
    return Spheres(np.round(spheres.centers, ROUND_DECIMALS), radii)


def _lloyd(surface: LinkSurface, centers: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimax Lloyd: cells to the sphere with most slack, spheres to their cells' enclosing ball.

    Returns the centres and each cell's sphere.
    """
    radii = np.zeros(len(centers))
    labels = np.full(len(surface.cells), -1)
    for _ in range(LLOYD_ITERATIONS):
        new_labels = np.argmin(_cell_reach(surface, centers) - radii, axis=1)
        if np.array_equal(new_labels, labels):
            break
        used, labels = np.unique(new_labels, return_inverse=True)
        balls = [
            _enclosing_ball(surface.points[np.unique(surface.cells[labels == j])])
            for j in range(len(used))
        ]
        centers = np.array([c for c, _ in balls])
        radii = np.array([r for _, r in balls])
    return centers, labels


def _climb(
    surface: LinkSurface,
    centers: np.ndarray,
    labels: np.ndarray,
    interior: np.ndarray,
    rng: np.random.Generator,
) -> tuple[np.ndarray, np.ndarray]:
    """Seeded hill climb on the union volume, moving one centre at a time.

    A move is a Gaussian step (its size grows on success, shrinks on failure) or, with
    probability `JUMP_PROBABILITY`, a jump to a random interior point. The cells keep their sphere
    across a move and are then re-dealt by `_assign`, so every candidate covers all cells and the
    climb can only improve on its start.
    """
    reach = _cell_reach(surface, centers)
    labels = labels.copy()
    radii = _assign(reach, labels, COVER_ROUNDS)
    volume = _boundary_volume(centers, radii, SPHERE_DIRECTIONS)
    step = np.full(len(centers), 0.2 * np.median(radii))
    for t in range(CLIMB_STEPS * len(centers)):
        j = t % len(centers)
        jump = rng.random() < JUMP_PROBABILITY
        trial = centers.copy()
        if jump:
            trial[j] = interior[rng.integers(len(interior))]
        else:
            trial[j] += step[j] * rng.standard_normal(3)
        trial_reach = reach.copy()
        trial_reach[:, j] = _reach_of(surface.points, surface.cells, trial[j])
        trial_labels = labels.copy()
        trial_radii = _assign(trial_reach, trial_labels, COVER_ROUNDS)
        trial_volume = _boundary_volume(trial, trial_radii, SPHERE_DIRECTIONS)
        better = trial_volume < volume
        if better:
            centers, reach, labels, radii, volume = (
                trial,
                trial_reach,
                trial_labels,
                trial_radii,
                trial_volume,
            )
        if not jump:
            step[j] *= 1.5 if better else 0.9
    return centers, radii


def _cell_reach(surface: LinkSurface, centers: np.ndarray) -> np.ndarray:
    """(cells, k): distance from each centre to each cell's farthest corner."""
    return np.stack([_reach_of(surface.points, surface.cells, c) for c in centers], axis=1)


@njit(cache=True)
def _reach_of(points: np.ndarray, cells: np.ndarray, center: np.ndarray) -> np.ndarray:
    dist = np.sqrt(((points - center) ** 2).sum(axis=1))
    reach = np.zeros(len(cells))
    for i in range(len(cells)):
        for corner in cells[i]:
            reach[i] = max(reach[i], dist[corner])
    return reach


@njit(cache=True)
def _assign(reach: np.ndarray, labels: np.ndarray, rounds: int) -> np.ndarray:
    """Radii that cover every cell given each cell's sphere (`labels`, updated in place).

    Each round gives every cell to the sphere it fits in with most slack and shrinks the radii to
    their farthest cells; a cell's own sphere always fits it, so no radius ever grows.
    """
    n, k = reach.shape
    radii = np.zeros(k)
    for _ in range(rounds + 1):
        radii[:] = 0.0
        for i in range(n):
            radii[labels[i]] = max(radii[labels[i]], reach[i, labels[i]])
        changed = False
        for i in range(n):
            best = labels[i]
            for j in range(k):
                if reach[i, j] - radii[j] < reach[i, best] - radii[best]:
                    best = j
            changed |= best != labels[i]
            labels[i] = best
        if not changed:
            break
    radii[:] = 0.0
    for i in range(n):
        radii[labels[i]] = max(radii[labels[i]], reach[i, labels[i]])
    return radii


@njit(cache=True)
def _boundary_volume(centers: np.ndarray, radii: np.ndarray, directions: np.ndarray) -> float:
    """Union volume from the divergence theorem, V = 1/3 * integral of x.n over the union's
    boundary, sampled at fixed directions on each sphere (fast, deterministic)."""
    weights = radii**3  # origin near the union; empty spheres must not move it
    c = centers - (weights[:, None] * centers).sum(axis=0) / weights.sum()
    volume = 0.0
    for j in range(len(c)):
        flux = 0.0
        for u in directions:
            x0, x1, x2 = (
                c[j, 0] + radii[j] * u[0],
                c[j, 1] + radii[j] * u[1],
                c[j, 2] + radii[j] * u[2],
            )
            exposed = True
            for i in range(len(c)):
                d2 = (x0 - c[i, 0]) ** 2 + (x1 - c[i, 1]) ** 2 + (x2 - c[i, 2]) ** 2
                if i != j and d2 < radii[i] ** 2:
                    exposed = False
                    break
            if exposed:
                flux += c[j, 0] * u[0] + c[j, 1] * u[1] + c[j, 2] * u[2] + radii[j]
        volume += 4 * np.pi * radii[j] ** 2 / 3 * flux / len(directions)
    return volume


def _fibonacci_sphere(n: int) -> np.ndarray:
    """n nearly evenly spread unit vectors (a Fibonacci lattice), (n, 3)."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    phi = np.pi * (1 + 5**0.5) * i
    s = np.sqrt(1 - z * z)
    return np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=1)


# Fixed unit directions at which each sphere's boundary is sampled (union volume, bulge).
SPHERE_DIRECTIONS = _fibonacci_sphere(BOUNDARY_DIRECTIONS)


def _enclosing_ball(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Minimum enclosing ball; the radius is the exact farthest distance from the found centre."""
    try:
        hull = points[ConvexHull(points).vertices]
    except QhullError:  # flat or tiny sets: use every point
        hull = points
    start = (hull.min(axis=0) + hull.max(axis=0)) / 2
    scale = float(np.max(np.linalg.norm(hull - start, axis=1))) or 1.0
    p = (hull - start) / scale
    x0 = np.array([0.0, 0.0, 0.0, 1.0])
    res = minimize(
        lambda x: x[3],
        x0,
        jac=lambda x: np.array([0.0, 0.0, 0.0, 1.0]),
        constraints={
            "type": "ineq",
            "fun": lambda x: x[3] - np.sum((p - x[:3]) ** 2, axis=1),
            "jac": lambda x: np.hstack([2 * (p - x[:3]), np.ones((len(p), 1))]),
        },
        method="SLSQP",
        options={"ftol": 1e-12, "maxiter": 200},
    )
    center = start + scale * res.x[:3]
    return center, float(np.max(np.linalg.norm(points - center, axis=1)))
