"""Box and cylinder parts for the sphere fit: their surface cells, inside test, volume, bounding
box and random surface points (boxes axis-aligned, cylinders along z, both centred at `pos`).

Box faces are gridded into rectangles no wider than `CELL_M`. Cylinder sides and caps are cut
into angular sectors; each cell also holds the point where the tangents at its two end angles
meet, so the curved rim lies inside the cell's hull.
"""

from __future__ import annotations

import numpy as np

from picksim.robots.parts import PartGeom
from picksim.robots.sphere_fit_settings import CELL_M


def box_corners(g: PartGeom) -> np.ndarray:
    """The 8 corners of a box part, (8, 3)."""
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return np.asarray(g.pos) + signs * np.asarray(g.size)


def cylinder_rims(g: PartGeom, n: int = 64) -> np.ndarray:
    """`n` points on each of the two rim circles of a cylinder part, (2n, 3)."""
    radius, half = g.size
    t = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    ring = np.stack([radius * np.cos(t), radius * np.sin(t), np.zeros(n)], 1)
    return np.concatenate([ring + (0, 0, -half), ring + (0, 0, half)]) + np.asarray(g.pos)


def part_cells(g: PartGeom) -> tuple[np.ndarray, np.ndarray]:
    """The surface cells of a part, (c, m, 3) corners, and its key points (box corners or rim
    points) that the report counts as its vertices."""
    if g.shape not in _CELLS:
        raise ValueError(f"part {g.name!r}: cannot fit spheres to shape {g.shape!r}")
    return _CELLS[g.shape](g)


def pad_cells(cell_lists: list[np.ndarray]) -> np.ndarray:
    """Cells with different corner counts in one (c, m, 3) array, short ones repeating their first
    corner (a repeated corner leaves a cell's hull unchanged)."""
    width = max(c.shape[1] for c in cell_lists)
    padded = [
        np.concatenate([c, np.repeat(c[:, :1], width - c.shape[1], 1)], 1) for c in cell_lists
    ]
    return np.concatenate(padded)


def _box_cells(g: PartGeom) -> tuple[np.ndarray, np.ndarray]:
    half = np.asarray(g.size)
    cells = []
    for axis in range(3):
        u, v = [a for a in range(3) if a != axis]
        nu, nv = (max(1, int(np.ceil(2 * half[a] / CELL_M))) for a in (u, v))
        su, sv = np.linspace(-half[u], half[u], nu + 1), np.linspace(-half[v], half[v], nv + 1)
        for side in (-1.0, 1.0):
            grid = np.zeros((nu + 1, nv + 1, 3))
            grid[..., axis] = side * half[axis]
            grid[..., u], grid[..., v] = np.meshgrid(su, sv, indexing="ij")
            quads = [grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]]
            cells.append(np.stack(quads, 2).reshape(-1, 4, 3))
    return np.concatenate(cells) + np.asarray(g.pos), box_corners(g)


def _cylinder_cells(g: PartGeom) -> tuple[np.ndarray, np.ndarray]:
    radius, half = g.size
    n_theta = max(16, int(np.ceil(2 * np.pi * radius / CELL_M)))
    theta = np.linspace(0.0, 2 * np.pi, n_theta + 1)
    t0, t1 = theta[:-1], theta[1:]
    tangent_r = 1.0 / np.cos(np.pi / n_theta)  # where the tangents at t0 and t1 meet

    def ring(rho: float, t: np.ndarray, z: float) -> np.ndarray:
        return np.stack([rho * np.cos(t), rho * np.sin(t), np.full_like(t, z)], 1)

    def sector(rho: float, z: float) -> list[np.ndarray]:
        return [ring(rho, t0, z), ring(rho, t1, z), ring(rho * tangent_r, (t0 + t1) / 2, z)]

    cells = []
    heights = np.linspace(-half, half, max(1, int(np.ceil(2 * half / CELL_M))) + 1)
    for z0, z1 in zip(heights[:-1], heights[1:], strict=True):
        cells.append(np.stack(sector(radius, z0) + sector(radius, z1), 1))
    radii = np.linspace(0.0, radius, max(1, int(np.ceil(radius / CELL_M))) + 1)
    for z in (-half, half):
        for r0, r1 in zip(radii[:-1], radii[1:], strict=True):
            cells.append(np.stack([ring(r0, t0, z), ring(r0, t1, z)] + sector(r1, z), 1))
    return pad_cells(cells) + np.asarray(g.pos), cylinder_rims(g)


_CELLS = {"box": _box_cells, "cylinder": _cylinder_cells}


def inside_part(g: PartGeom, q: np.ndarray) -> np.ndarray:
    """(n,) bool: which points q (n, 3) lie in the part."""
    d = q - np.asarray(g.pos)
    if g.shape == "box":
        return np.all(np.abs(d) <= np.asarray(g.size), axis=1)
    radius, half = g.size
    return (d[:, 0] ** 2 + d[:, 1] ** 2 <= radius**2) & (np.abs(d[:, 2]) <= half)


def part_volume(g: PartGeom) -> float:
    """The exact volume of the part."""
    if g.shape == "box":
        return float(8 * np.prod(g.size))
    radius, half = g.size
    return float(np.pi * radius**2 * 2 * half)


def part_bounds(g: PartGeom) -> tuple[np.ndarray, np.ndarray]:
    """The part's axis-aligned bounding box, (lo, hi)."""
    half = np.asarray(g.size if g.shape == "box" else (g.size[0], g.size[0], g.size[1]))
    return np.asarray(g.pos) - half, np.asarray(g.pos) + half


def sample_parts(geoms: tuple[PartGeom, ...], rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniform random points on the surfaces of the primitives (area-weighted)."""
    areas = np.array([_part_area(g) for g in geoms])
    counts = rng.multinomial(n, areas / areas.sum())
    return np.concatenate([_sample_part(g, rng, m) for g, m in zip(geoms, counts, strict=True)])


def _part_area(g: PartGeom) -> float:
    if g.shape == "box":
        a, b, c = g.size
        return float(8 * (a * b + b * c + c * a))
    radius, half = g.size
    return float(2 * np.pi * radius * (radius + 2 * half))


def _sample_part(g: PartGeom, rng: np.random.Generator, n: int) -> np.ndarray:
    if g.shape == "box":
        half = np.asarray(g.size)
        p = rng.uniform(-half, half, (n, 3))
        face_areas = np.array([half[1] * half[2], half[0] * half[2], half[0] * half[1]])
        axis = rng.choice(3, n, p=face_areas / face_areas.sum())
        p[np.arange(n), axis] = half[axis] * rng.choice((-1.0, 1.0), n)
        return p + np.asarray(g.pos)
    radius, half = g.size
    on_side = rng.random(n) < half / (radius + half)
    theta = rng.uniform(0, 2 * np.pi, n)
    rho = np.where(on_side, radius, radius * np.sqrt(rng.random(n)))
    z = np.where(on_side, rng.uniform(-half, half, n), half * rng.choice((-1.0, 1.0), n))
    return np.stack([rho * np.cos(theta), rho * np.sin(theta), z], 1) + np.asarray(g.pos)
