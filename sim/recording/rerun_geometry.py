"""MuJoCo geoms as Rerun archetypes, in the geom's own frame (the caller places the frame)."""

from __future__ import annotations

import mujoco
import numpy as np
import rerun as rr

FLOOR_HALF_THICKNESS_M = 0.005


def rgba8(rgba: np.ndarray) -> list[int]:
    return [int(round(255 * float(c))) for c in np.clip(rgba, 0.0, 1.0)]


def quat_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions are (w, x, y, z); Rerun's are (x, y, z, w)."""
    q = np.asarray(quat_wxyz, dtype=float)
    return q[..., [1, 2, 3, 0]]


def _vertex_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    normals = np.zeros_like(vertices)
    tri = vertices[faces]
    face_n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    for k in range(3):
        np.add.at(normals, faces[:, k], face_n)
    norm = np.linalg.norm(normals, axis=1, keepdims=True)
    return normals / np.where(norm > 0, norm, 1.0)


def _mesh(model: mujoco.MjModel, mesh_id: int, color: list[int]) -> rr.Mesh3D:
    v0, nv = model.mesh_vertadr[mesh_id], model.mesh_vertnum[mesh_id]
    f0, nf = model.mesh_faceadr[mesh_id], model.mesh_facenum[mesh_id]
    vertices = np.asarray(model.mesh_vert[v0 : v0 + nv], dtype=np.float32)
    faces = np.asarray(model.mesh_face[f0 : f0 + nf], dtype=np.uint32)
    return rr.Mesh3D(
        vertex_positions=vertices,
        triangle_indices=faces,
        vertex_normals=_vertex_normals(vertices, faces),
        albedo_factor=color,
    )


def _heightfield(model: mujoco.MjModel, hfield_id: int, color: list[int]) -> rr.Mesh3D:
    nrow, ncol = model.hfield_nrow[hfield_id], model.hfield_ncol[hfield_id]
    sx, sy, sz, _base = model.hfield_size[hfield_id]
    adr = model.hfield_adr[hfield_id]
    z = model.hfield_data[adr : adr + nrow * ncol].reshape(nrow, ncol) * sz
    ys, xs = np.meshgrid(np.linspace(-sy, sy, nrow), np.linspace(-sx, sx, ncol), indexing="ij")
    vertices = np.stack([xs, ys, z], axis=-1).reshape(-1, 3).astype(np.float32)
    idx = np.arange(nrow * ncol).reshape(nrow, ncol)
    a, b, c, d = idx[:-1, :-1], idx[:-1, 1:], idx[1:, :-1], idx[1:, 1:]
    faces = np.concatenate(
        [np.stack([a, b, d], -1).reshape(-1, 3), np.stack([a, d, c], -1).reshape(-1, 3)]
    ).astype(np.uint32)
    return rr.Mesh3D(
        vertex_positions=vertices,
        triangle_indices=faces,
        vertex_normals=_vertex_normals(vertices, faces),
        albedo_factor=color,
    )


def geom_archetype(model: mujoco.MjModel, geom: int) -> rr.AsComponents | None:
    """The geom's shape centred on its own frame, or None for shapes we do not draw."""
    kind = model.geom_type[geom]
    size = model.geom_size[geom]
    color = rgba8(model.geom_rgba[geom])
    g = mujoco.mjtGeom
    if kind == g.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_ELLIPSOID:
        return rr.Ellipsoids3D(half_sizes=[size], colors=[color], fill_mode="solid")
    if kind == g.mjGEOM_CAPSULE:
        return rr.Capsules3D(
            lengths=[2 * size[1]],
            radii=[size[0]],
            translations=[[0.0, 0.0, -size[1]]],
            colors=[color],
        )
    if kind == g.mjGEOM_CYLINDER:
        return rr.Cylinders3D(
            lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid"
        )
    if kind == g.mjGEOM_MESH:
        return _mesh(model, int(model.geom_dataid[geom]), color)
    if kind == g.mjGEOM_HFIELD:
        return _heightfield(model, int(model.geom_dataid[geom]), color)
    if kind == g.mjGEOM_PLANE:
        half = [size[0] or 50.0, size[1] or 50.0, FLOOR_HALF_THICKNESS_M]
        return rr.Boxes3D(
            half_sizes=[half], centers=[[0, 0, -half[2]]], colors=[color], fill_mode="solid"
        )
    return None
