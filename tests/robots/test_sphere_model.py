"""The planning sphere model: conservative, not too loose, and in sync with what it was fit to.

Coverage and volumes are checked here with samples of their own, independent of the fitting code.
"""

from __future__ import annotations

import numpy as np
import pytest

from picksim.robots.arm_description import builtin_arm
from picksim.robots.fit_spheres import input_digest
from picksim.robots.parts import PartGeom
from picksim.robots.sphere_fit_settings import sphere_counts
from picksim.robots.sphere_fit_surface import link_geoms
from picksim.robots.sphere_model import load_sphere_model
from picksim.robots.stl import read_stl
from picksim.robots.ur_source import UR_LINKS, UR_MODELS, ur_collision_mesh

TOL_M = 1e-9
PRIMITIVE_LINKS = ("mobile_base", "tool")
# Union-of-spheres volume over solid volume; the fit gives 1.4-1.7 on most links (see fit_report).
# base_link is a flat disc (5.1), the base's bin is hollow (2.1), a short wrist_3 gets 3 spheres
# (UR10: 2.35).
MAX_UNION_RATIO = {"base_link": 6.0, "wrist_3_link": 2.4, "mobile_base": 2.4}
DEFAULT_MAX_UNION_RATIO = 2.0


ARM_LINKS = [(robot, link) for robot in UR_MODELS for link in UR_LINKS]
PART_LINKS = [(robot, link) for robot in UR_MODELS for link in PRIMITIVE_LINKS]


def spheres(robot: str):
    return load_sphere_model(builtin_arm(robot))


def inside_union(robot: str, link: str, points: np.ndarray) -> np.ndarray:
    model = spheres(robot)
    dist = np.linalg.norm(points[:, None] - model.centers[link][None], axis=2)
    return np.any(dist <= model.radii[link] + TOL_M, axis=1)


def mesh_triangles(robot: str, link: str) -> np.ndarray:
    vertices, faces = read_stl(ur_collision_mesh(link, robot))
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


@pytest.mark.parametrize("robot", UR_MODELS)
def test_loader_returns_arrays_per_link(robot: str) -> None:
    model = spheres(robot)
    assert model.links == (*UR_LINKS, *PRIMITIVE_LINKS)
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


@pytest.mark.parametrize("robot", UR_MODELS)
def test_json_is_in_sync_with_the_fit_inputs(robot: str) -> None:
    model, arm = spheres(robot), builtin_arm(robot)
    assert model.input_digest == input_digest(arm), (
        f"the shipped spheres of {robot} are stale: rerun `python -m picksim.robots.fit_spheres`"
    )
    counts = sphere_counts(arm)
    assert set(model.links) == set(counts)
    for link in model.links:
        assert len(model.radii[link]) <= counts[link]


def test_the_ur_arms_differ_and_the_parts_do_not() -> None:
    ur3, ur5, ur10 = (spheres(r) for r in ("ur3", "ur5", "ur10"))
    span = {r.input_digest: float(np.ptp(r.centers["forearm_link"], axis=0).max()) for r in
            (ur3, ur5, ur10)}  # fmt: skip
    assert span[ur3.input_digest] < span[ur5.input_digest] < span[ur10.input_digest]
    for link in PRIMITIVE_LINKS:
        assert np.array_equal(ur3.radii[link], ur10.radii[link])


@pytest.mark.parametrize(("robot", "link"), ARM_LINKS)
def test_every_mesh_vertex_is_inside_its_links_spheres(robot: str, link: str) -> None:
    vertices, _ = read_stl(ur_collision_mesh(link, robot))
    outside = vertices[~inside_union(robot, link, vertices)]
    assert len(outside) == 0, f"{link}: {len(outside)} vertices outside, e.g. {outside[:3]}"


@pytest.mark.parametrize(("robot", "link"), ARM_LINKS)
def test_mesh_faces_are_inside_not_only_vertices(robot: str, link: str) -> None:
    triangles = mesh_triangles(robot, link)
    points = face_samples(triangles, np.random.default_rng(7), 30)
    assert inside_union(robot, link, points).all()


@pytest.mark.parametrize(("robot", "link"), PART_LINKS)
def test_primitive_corners_rims_and_faces_are_inside(robot: str, link: str) -> None:
    for g in link_geoms()[link]:
        points = primitive_surface_points(g)
        outside = points[~inside_union(robot, link, points)]
        assert len(outside) == 0, f"{link}/{g.name}: {len(outside)} points out, e.g. {outside[:3]}"


@pytest.mark.parametrize(("robot", "link"), ARM_LINKS + PART_LINKS)
def test_spheres_are_not_absurdly_loose(robot: str, link: str) -> None:
    model = spheres(robot)
    centers, radii = model.centers[link], model.radii[link]
    lo, hi = (centers - radii[:, None]).min(0), (centers + radii[:, None]).max(0)
    q = np.random.default_rng(11).uniform(lo, hi, (200_000, 3))
    box_volume = float(np.prod(hi - lo))
    union = box_volume * float(np.mean(inside_union(robot, link, q)))
    if link in PRIMITIVE_LINKS:
        solid = box_volume * float(np.mean(inside_primitives(link_geoms()[link], q)))
    else:
        solid = signed_volume(mesh_triangles(robot, link))
    ratio = union / solid
    report = model.fit_report[link]
    assert ratio <= MAX_UNION_RATIO.get(link, DEFAULT_MAX_UNION_RATIO)
    assert ratio == pytest.approx(report["union_volume_ratio"], rel=0.03)
    assert solid == pytest.approx(report["volume_m3"], rel=0.01)
