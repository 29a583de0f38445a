"""What the sphere fit covers: each link's surface, cut into small cells, and its solid.

The arm's links use their STL collision meshes (`arm_meshes`: placed in the link frame as the
URDF says).
`mobile_base` is the union of `parts.BASE_GEOMS` and `parts.bin_geoms()` in the `mobile_base`
frame; `tool` is `parts.TOOL_GEOMS` in the arm's flange frame.

Each surface is cut into "cells", each given by corners whose convex hull contains that piece of
the true surface (mesh triangles in `sphere_fit_mesh`, box and cylinder pieces in
`sphere_fit_primitives`). A ball is convex, so a ball that holds a cell's corners holds the whole
cell: spheres that hold every cell cover every point of the surface, not only some samples.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import NamedTuple

import numpy as np

from picksim.robots.arm_description import ArmDescription
from picksim.robots.arm_meshes import LinkMesh, arm_link_meshes
from picksim.robots.parts import BASE_GEOMS, TOOL_GEOMS, PartGeom, bin_geoms
from picksim.robots.sphere_fit_mesh import (
    bisect_triangles,
    sample_triangles,
    signed_volume,
    winding_number,
)
from picksim.robots.sphere_fit_primitives import (
    inside_part,
    pad_cells,
    part_bounds,
    part_cells,
    part_volume,
    sample_parts,
)
from picksim.robots.sphere_fit_settings import CELL_M, INTERIOR_GRID_POINTS, VOLUME_GRID_POINTS
from picksim.robots.stl import read_stl


class LinkSurface(NamedTuple):
    """What the fit covers for one link, in the link frame."""

    points: np.ndarray  # (p, 3) cell corners
    cells: np.ndarray  # (c, m) indices into points; a cell's hull holds a piece of surface
    vertices: np.ndarray  # (v, 3) mesh vertices, or box corners and cylinder rim points
    inside: Callable[[np.ndarray], np.ndarray]  # (n, 3) -> (n,) bool: in the solid
    volume: float
    sample_surface: Callable[[np.random.Generator, int], np.ndarray]  # random surface points


def link_geoms() -> dict[str, tuple[PartGeom, ...]]:
    """The links built from primitives, and their shapes."""
    return {"mobile_base": BASE_GEOMS + bin_geoms(), "tool": TOOL_GEOMS}


def link_surface(link: str, arm: ArmDescription) -> LinkSurface:
    """The surface of any link of the robot with `arm` on the base."""
    geoms = link_geoms()
    return (
        primitive_surface(geoms[link])
        if link in geoms
        else mesh_surface(arm_link_meshes(arm)[link])
    )


def mesh_triangles(meshes: tuple[LinkMesh, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (v, 3) and triangles (t, 3, 3) of a link's meshes in the link frame."""
    vertices, triangles = [], []
    for mesh in meshes:
        v, faces = read_stl(mesh.path)
        if not mesh.is_identity():
            v = (v * mesh.scale) @ mesh.placement[:3, :3].T + mesh.placement[:3, 3]
        vertices.append(v)
        triangles.append(v[faces])
    return np.concatenate(vertices), np.concatenate(triangles)


def mesh_surface(meshes: tuple[LinkMesh, ...] | Path) -> LinkSurface:
    """Cells of a link's closed STL meshes (or one STL file): triangles bisected to `CELL_M`."""
    if isinstance(meshes, Path):
        meshes = (LinkMesh(meshes, np.eye(4), np.ones(3)),)
    vertices, triangles = mesh_triangles(meshes)
    cells = bisect_triangles(triangles, CELL_M)
    points, inverse = np.unique(cells.reshape(-1, 3), axis=0, return_inverse=True)
    return LinkSurface(
        points=points,
        cells=inverse.reshape(-1, 3),
        vertices=vertices,
        inside=lambda q: winding_number(q, triangles) > 0.5,
        volume=signed_volume(triangles),
        sample_surface=lambda rng, n: sample_triangles(triangles, rng, n),
    )


def primitive_surface(geoms: tuple[PartGeom, ...]) -> LinkSurface:
    """Cells of a union of axis-aligned boxes and z-axis cylinders."""
    cell_lists, key_points = [], []
    for g in geoms:
        cells, keys = part_cells(g)
        cell_lists.append(cells)
        key_points.append(keys)
    corners = pad_cells(cell_lists)
    points, inverse = np.unique(corners.reshape(-1, 3), axis=0, return_inverse=True)
    return LinkSurface(
        points=points,
        cells=inverse.reshape(corners.shape[:2]),
        vertices=np.concatenate(key_points),
        inside=lambda q: np.any([inside_part(g, q) for g in geoms], axis=0),
        volume=union_volume(
            [part_volume(g) for g in geoms],
            [part_bounds(g) for g in geoms],
            lambda q: np.stack([inside_part(g, q) for g in geoms], axis=1),
        ),
        sample_surface=lambda rng, n: sample_parts(geoms, rng, n),
    )


def interior_points(surface: LinkSurface) -> np.ndarray:
    """The points of a regular grid of `INTERIOR_GRID_POINTS` over the surface's bounding box
    that lie in the solid: where the fit starts and jumps its centres, and the report checks
    the inside is covered."""
    grid = grid_points(surface.points.min(axis=0), surface.points.max(axis=0), INTERIOR_GRID_POINTS)
    return grid[surface.inside(grid)]


def grid_points(lo: np.ndarray, hi: np.ndarray, n: int) -> np.ndarray:
    """Cell centres of a regular grid of about n cells over the box [lo, hi]."""
    step = (np.prod(np.maximum(hi - lo, 1e-9)) / n) ** (1 / 3)
    axes = [
        np.arange(a + step / 2, b, step) if b - a > step else np.array([(a + b) / 2])
        for a, b in zip(lo, hi, strict=True)
    ]
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)


def union_volume(
    volumes: list[float],
    boxes: list[tuple[np.ndarray, np.ndarray]],
    members: Callable[[np.ndarray], np.ndarray],
) -> float:
    """Volume of a union of shapes, overlaps counted once.

    Each shape contributes its exact volume times the mean, over grid points inside it, of
    1 / (number of shapes holding the point); `members(q)` is the (n, shapes) membership table.
    """
    total = 0.0
    for i, (volume, (lo, hi)) in enumerate(zip(volumes, boxes, strict=True)):
        inside = members(grid_points(lo, hi, VOLUME_GRID_POINTS))
        own = inside[inside[:, i]]
        total += volume * float(np.mean(1.0 / own.sum(axis=1)))
    return total
