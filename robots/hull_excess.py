"""How far each link's convex hull reaches past its planning spheres.

MuJoCo collides meshes as their convex hulls; the spheres are fitted to the meshes themselves, so
where a mesh is concave (between the motors of a long link) the hull bulges past them (the UR5's
upper arm and forearm by about 30 mm). The planner grows those links' spheres by what the
obstacle margin does not cover (`planner.pick.robot_body`); this measures it, per robot, on the
hull's vertices and a seeded sample of its faces.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

from picksim.robots.arm_description import ArmDescription
from picksim.robots.arm_meshes import arm_link_meshes
from picksim.robots.sphere_fit_mesh import sample_triangles
from picksim.robots.sphere_fit_surface import mesh_triangles
from picksim.robots.sphere_model import SphereModel

FACE_SAMPLES = 20_000
SEED = 0


def hull_excess(arm: ArmDescription, spheres: SphereModel) -> dict[str, float]:
    """Link -> the largest distance (m, >= 0) from a point of its mesh's convex hull to the
    union of its spheres, for every mesh link of the arm (`Robot.hull_excess` keeps it)."""
    rng = np.random.default_rng(SEED)
    out = {}
    for link, meshes in arm_link_meshes(arm).items():
        vertices, _ = mesh_triangles(meshes)
        hull = ConvexHull(vertices)
        faces = vertices[hull.simplices]
        points = np.concatenate(
            [vertices[hull.vertices], sample_triangles(faces, rng, FACE_SAMPLES)]
        )
        c, r = spheres.centers[link], spheres.radii[link]
        gap = (np.linalg.norm(points[:, None] - c[None], axis=2) - r).min(axis=1)
        out[link] = max(0.0, float(gap.max()))
    return out
