"""The sphere fit's pieces on small shapes: cells hold the surface, the fit covers every cell."""

from __future__ import annotations

import numpy as np
import pytest

from picksim.robots.parts import PartGeom
from picksim.robots.sphere_fit import fit_link, rounded_spheres
from picksim.robots.sphere_fit_mesh import bisect_triangles, signed_volume
from picksim.robots.sphere_fit_primitives import part_volume
from picksim.robots.sphere_fit_report import covered, sphere_union_volume
from picksim.robots.sphere_fit_surface import primitive_surface

BOX = PartGeom("box", "box", (0.03, 0.02, 0.01), (0.1, 0.0, 0.0))
CYLINDER = PartGeom("cylinder", "cylinder", (0.02, 0.015), (0.0, 0.0, 0.05))


def test_bisection_bounds_edges_and_keeps_area() -> None:
    triangles = np.array([[[0.0, 0, 0], [0.1, 0, 0], [0, 0.03, 0]]])
    cells = bisect_triangles(triangles, 0.01)
    edges = np.linalg.norm(cells - np.roll(cells, -1, axis=1), axis=2)
    assert edges.max() <= 0.01

    def area(t: np.ndarray) -> float:
        return float(np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1).sum())

    assert area(cells) == pytest.approx(area(triangles))


def test_signed_volume_of_a_tetrahedron() -> None:
    p = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    outward = p[[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]]
    assert signed_volume(outward) == pytest.approx(1 / 6)


@pytest.mark.parametrize("geom", (BOX, CYLINDER))
def test_primitive_cells_hold_the_surface(geom: PartGeom) -> None:
    surface = primitive_surface((geom,))
    samples = surface.sample_surface(np.random.default_rng(3), 2000)
    # every sample lies in the hull of some cell: within reach of a ball around that cell
    corners = surface.points[surface.cells]
    center = corners.mean(axis=1)
    reach = np.linalg.norm(corners - center[:, None], axis=2).max(axis=1)
    dist = np.linalg.norm(samples[:, None] - center[None], axis=2)
    assert np.all((dist <= reach + 1e-12).any(axis=1))
    assert surface.volume == pytest.approx(part_volume(geom), rel=0.02)
    assert surface.inside(np.asarray([geom.pos])).all()


def test_fit_covers_every_cell_corner_and_is_seeded() -> None:
    surface = primitive_surface((BOX,))
    fits = [fit_link(surface, 2, np.random.default_rng(5)) for _ in range(2)]
    spheres = rounded_spheres(fits[0])
    assert 1 <= len(spheres.radii) <= 2
    assert covered(spheres, surface.points).all()
    assert np.array_equal(fits[0].centers, fits[1].centers)
    assert sphere_union_volume(spheres) >= part_volume(BOX)
