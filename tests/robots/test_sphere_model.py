"""The planning sphere model: conservative, not too loose, and in sync with what it was fit to.

Coverage and volumes are checked here with samples of their own, independent of the fitting code.
"""

from __future__ import annotations

import numpy as np
import pytest

from picksim.robots.fit_spheres import input_digest
from picksim.robots.parts import PartGeom
from picksim.robots.sphere_fit_settings import SPHERE_COUNTS
from picksim.robots.sphere_fit_surface import link_geoms
from picksim.robots.sphere_model import load_sphere_model
from picksim.robots.stl import read_stl
from picksim.robots.ur5_source import UR5_LINKS, ur5_collision_mesh

TOL_M = 1e-9
PRIMITIVE_LINKS = ("mobile_base", "tool")
# Union-of-spheres volume over solid volume; the fit gives 1.4-1.7 on most links (see fit_report).
# base_link is a flat disc (5.1) and the base's bin is hollow (2.1).
MAX_UNION_RATIO = {"base_link": 6.0, "wrist_3_link": 2.3, "mobile_base": 2.4}
DEFAULT_MAX_UNION_RATIO = 2.0


def inside_union(link: str, points: np.ndarray) -> np.ndarray:
    model = load_sphere_model()
    dist = np.linalg.norm(points[:, None] - model.centers[link][None], axis=2)
    return np.any(dist <= model.radii[link] + TOL_M, axis=1)


def mesh_triangles(link: str) -> np.ndarray:
    vertices, faces = read_stl(ur5_collision_mesh(link))
    return vertices[faces]


def face_samples(triangles: np.ndarray, rng: np.random.Generator, n: int) -> np.ndarray:
    """Random points on every triangle (not area-weighted: thin triangles get their share)."""
    u, v = rng.random((2, n, len(triangles), 1))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return (a + u * (b - a) + v * (c - a)).reshape(-1, 3)


def primitive_surface_points(g: PartGeom, step: float = 0.004) -> np.ndarray:
    """Box corners, edges and face grids; cylinder rims (offset angles), sides and caps."""
    pos = np.asarray(g.pos)
    if g.shape == "box":
        half = np.asarray(g.size)
        axes = [np.linspace(-h, h, max(2, int(2 * h / step)) + 1) for h in half]
        points = []
        for axis in range(3):
            for side in (-half[axis], half[axis]):
                face_axes = [axes[a] if a != axis else np.array([side]) for a in range(3)]
                points.append(np.stack(np.meshgrid(*face_axes, indexing="ij"), -1).reshape(-1, 3))
        return np.concatenate(points) + pos
    radius, half = g.size
    n = 720
    theta = (np.arange(n) + 0.5) * 2 * np.pi / n
    ring = np.stack([np.cos(theta), np.sin(theta), np.zeros(n)], 1)
    heights = np.linspace(-half, half, max(2, int(2 * half / step)) + 1)
    rhos = np.linspace(0, radius, max(2, int(radius / step)) + 1)
    side = [radius * ring + (0, 0, z) for z in heights]
    caps = [rho * ring + (0, 0, z) for rho in rhos for z in (-half, half)]
    return np.concatenate(side + caps) + pos


def inside_primitives(geoms: tuple[PartGeom, ...], q: np.ndarray) -> np.ndarray:
    hit = np.zeros(len(q), bool)
    for g in geoms:
        d = q - np.asarray(g.pos)
        if g.shape == "box":
            hit |= np.all(np.abs(d) <= np.asarray(g.size), axis=1)
        else:
            radius, half = g.size
            hit |= (d[:, 0] ** 2 + d[:, 1] ** 2 <= radius**2) & (np.abs(d[:, 2]) <= half)
    return hit


def signed_volume(triangles: np.ndarray) -> float:
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)


def test_loader_returns_arrays_per_link() -> None:
    model = load_sphere_model()
    assert model.links == (*UR5_LINKS, *PRIMITIVE_LINKS)
    for link in model.links:
        centers, radii = model.centers[link], model.radii[link]
        assert centers.dtype == np.float64 and centers.ndim == 2 and centers.shape[1] == 3
        assert radii.shape == (len(centers),) and len(radii) >= 1
        assert np.all(radii > 0) and np.all(np.isfinite(centers))
        assert not centers.flags.writeable and not radii.flags.writeable
        assert model.fit_report[link]["spheres"] == len(radii)
    index, centers, radii = model.stacked()
    total = model.fit_report["total"]["spheres"]
    assert index.shape == (total,) and centers.shape == (total, 3) and radii.shape == (total,)
    assert np.array_equal(radii[index == 2], model.radii[model.links[2]])


def test_json_is_in_sync_with_the_fit_inputs() -> None:
    model = load_sphere_model()
    assert model.input_digest == input_digest(), (
        "robots/data/spheres.json is stale: rerun `python -m robots.fit_spheres`"
    )
    assert set(model.links) == set(SPHERE_COUNTS)
    for link in model.links:
        assert len(model.radii[link]) <= SPHERE_COUNTS[link]


@pytest.mark.parametrize("link", UR5_LINKS)
def test_every_mesh_vertex_is_inside_its_links_spheres(link: str) -> None:
    vertices, _ = read_stl(ur5_collision_mesh(link))
    outside = vertices[~inside_union(link, vertices)]
    assert len(outside) == 0, f"{link}: {len(outside)} vertices outside, e.g. {outside[:3]}"


@pytest.mark.parametrize("link", UR5_LINKS)
def test_mesh_faces_are_inside_not_only_vertices(link: str) -> None:
    triangles = mesh_triangles(link)
    points = face_samples(triangles, np.random.default_rng(7), 30)
    assert inside_union(link, points).all()


@pytest.mark.parametrize("link", PRIMITIVE_LINKS)
def test_primitive_corners_rims_and_faces_are_inside(link: str) -> None:
    for g in link_geoms()[link]:
        points = primitive_surface_points(g)
        outside = points[~inside_union(link, points)]
        assert len(outside) == 0, f"{link}/{g.name}: {len(outside)} points out, e.g. {outside[:3]}"


@pytest.mark.parametrize("link", (*UR5_LINKS, *PRIMITIVE_LINKS))
def test_spheres_are_not_absurdly_loose(link: str) -> None:
    model = load_sphere_model()
    centers, radii = model.centers[link], model.radii[link]
    lo, hi = (centers - radii[:, None]).min(0), (centers + radii[:, None]).max(0)
    q = np.random.default_rng(11).uniform(lo, hi, (200_000, 3))
    box_volume = float(np.prod(hi - lo))
    union = box_volume * float(np.mean(inside_union(link, q)))
    if link in PRIMITIVE_LINKS:
        solid = box_volume * float(np.mean(inside_primitives(link_geoms()[link], q)))
    else:
        solid = signed_volume(mesh_triangles(link))
    ratio = union / solid
    report = model.fit_report[link]
    assert ratio <= MAX_UNION_RATIO.get(link, DEFAULT_MAX_UNION_RATIO)
    assert ratio == pytest.approx(report["union_volume_ratio"], rel=0.03)
    assert solid == pytest.approx(report["volume_m3"], rel=0.01)
