"""How good a link's sphere fit is: counts, volumes, coverage and bulge, and the printed table.

The solid's volume is the signed tetrahedra of the closed STL, or for primitives each shape's
exact volume with overlaps counted once on a grid. The union-of-spheres volume weights each
ball's exact volume by a grid estimate of how many balls share its points. Coverage is checked
on a seeded random sample of the surface and on a grid inside the solid; the bulge is how far
the spheres reach out of the solid (to the nearest surface sample). The bin on the base is
hollow: its inside counts as loose volume.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from picksim.robots.sphere_fit import SPHERE_DIRECTIONS, Spheres
from picksim.robots.sphere_fit_settings import SURFACE_SAMPLES
from picksim.robots.sphere_fit_surface import LinkSurface, interior_points, union_volume


def link_report(surface: LinkSurface, spheres: Spheres, rng: np.random.Generator) -> dict[str, Any]:
    """Counts, volumes and coverage of one link's fit."""
    interior = interior_points(surface)
    samples = surface.sample_surface(rng, SURFACE_SAMPLES)
    return {
        "spheres": len(spheres.radii),
        "vertices": len(surface.vertices),
        "cells": len(surface.cells),
        "volume_m3": round(surface.volume, 9),
        "sphere_volume_ratio": round(
            float(np.sum(4 / 3 * np.pi * spheres.radii**3)) / surface.volume, 3
        ),
        "union_volume_ratio": round(sphere_union_volume(spheres) / surface.volume, 3),
        "vertices_covered": float(np.mean(covered(spheres, surface.vertices))),
        "surface_sample_covered": float(np.mean(covered(spheres, samples))),
        "interior_covered": round(float(np.mean(covered(spheres, interior))), 4),
        "max_bulge_m": round(_max_bulge(surface, spheres, samples), 4),
    }


def _max_bulge(surface: LinkSurface, spheres: Spheres, samples: np.ndarray) -> float:
    """How far the union of spheres reaches out of the solid: the largest distance from a point
    of the union's boundary outside the solid to the nearest surface sample or cell corner."""
    c, r = spheres
    boundary = (c[:, None] + r[:, None, None] * SPHERE_DIRECTIONS[None]).reshape(-1, 3)
    inside_other = np.linalg.norm(boundary[:, None] - c[None], axis=2) < r - 1e-9
    boundary = boundary[~inside_other.any(axis=1)]
    outside = boundary[~surface.inside(boundary)]
    distance, _ = cKDTree(np.concatenate([samples, surface.points])).query(outside)
    return float(distance.max())


def sphere_union_volume(spheres: Spheres) -> float:
    """Volume of the union of the balls."""
    c, r = spheres
    return union_volume(
        list(4 / 3 * np.pi * r**3),
        [(ci - ri, ci + ri) for ci, ri in zip(c, r, strict=True)],
        lambda q: np.linalg.norm(q[:, None] - c[None], axis=2) <= r,
    )


def covered(spheres: Spheres, points: np.ndarray) -> np.ndarray:
    """(n,) bool: which points lie in the union of the balls."""
    c, r = spheres
    return np.any(np.linalg.norm(points[:, None] - c[None], axis=2) <= r, axis=1)


def format_table(report: dict[str, dict]) -> str:
    """The fit report as a plain-text table."""
    rows = [
        f"{'link':16}{'spheres':>8}{'vertices':>9}{'volume cm3':>12}{'sum/vol':>9}"
        f"{'union/vol':>10}{'surface covered':>16}{'bulge mm':>9}"
    ]
    for link, r in report.items():
        if link != "total":
            rows.append(
                f"{link:16}{r['spheres']:8d}{r['vertices']:9d}{r['volume_m3'] * 1e6:12.1f}"
                f"{r['sphere_volume_ratio']:9.2f}{r['union_volume_ratio']:10.2f}"
                f"{r['surface_sample_covered']:16.4f}{r['max_bulge_m'] * 1e3:9.1f}"
            )
    rows.append(f"{'total':16}{report['total']['spheres']:8d}")
    return "\n".join(rows)
