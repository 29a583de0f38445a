"""Analytic geometry of primitives: signed distances and bounding boxes, vectorised with numpy.

Used by validation (fruit against obstacles), by the generators (clearances) and by other packages
(rasterising a floor grid, conservative collision checks). Sizes follow the MuJoCo convention of
`scenes.model`: box = half extents, sphere = (radius,), capsule/cylinder = (radius, half_length)
along the local z axis. Quaternions are (w, x, y, z).
"""

from __future__ import annotations

import numpy as np

from picksim.scenes.model import Primitive, Quat, Vec3


def quat_to_matrix(quat: Quat | np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion (w, x, y, z)."""
    w, x, y, z = (float(v) for v in quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quat_from_z_axis(axis: np.ndarray) -> Quat:
    """The shortest-arc unit quaternion that turns the local z axis onto `axis` (any length > 0)."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    # q = (1 + z.a, z x a) normalised, with z x a = (-a_y, a_x, 0). Near the antiparallel
    # case 1 + a_z cancels catastrophically; 1 + a_z = (a_x^2 + a_y^2) / (1 - a_z) does not.
    side = a[0] * a[0] + a[1] * a[1]
    w = 1.0 + a[2] if a[2] >= 0 else side / (1.0 - a[2])
    if w == 0.0 and side == 0.0:
        return (0.0, 1.0, 0.0, 0.0)  # exactly antiparallel: half turn about x (not unique)
    q = np.array([w, -a[1], a[0], 0.0])
    q /= np.linalg.norm(q)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def segment_pose(start: np.ndarray, end: np.ndarray) -> tuple[Vec3, Quat, float]:
    """Pose of a capsule or cylinder whose axis runs from `start` to `end`.

    Returns (centre, quat, half_length).
    """
    p0 = np.asarray(start, dtype=float)
    p1 = np.asarray(end, dtype=float)
    centre = (p0 + p1) / 2.0
    half_length = float(np.linalg.norm(p1 - p0)) / 2.0
    quat = quat_from_z_axis(p1 - p0)
    return (float(centre[0]), float(centre[1]), float(centre[2])), quat, half_length


def to_local(points: np.ndarray, primitive: Primitive) -> np.ndarray:
    """Points (N, 3) in world coordinates expressed in the primitive's frame."""
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    rot = quat_to_matrix(primitive.quat)
    return (p - np.asarray(primitive.pos)) @ rot  # row-vector form of R^T (p - pos)


def signed_distance(points: np.ndarray, primitive: Primitive) -> np.ndarray:
    """Signed distance (N,) from points (N, 3) to the primitive's surface: < 0 inside, exact.

    Exact (not a bound) for all four shapes, so `distance - r > 0` means a sphere of radius r at
    the point is clear of the primitive.
    """
    q = to_local(points, primitive)
    size = primitive.size
    if primitive.shape == "sphere":
        return np.linalg.norm(q, axis=1) - size[0]
    if primitive.shape == "box":
        d = np.abs(q) - np.asarray(size)
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        inside = np.minimum(d.max(axis=1), 0.0)
        return outside + inside
    if primitive.shape == "capsule":
        radius, half_length = size
        nearest_z = np.clip(q[:, 2], -half_length, half_length)
        offset = q - np.stack([np.zeros_like(nearest_z), np.zeros_like(nearest_z), nearest_z], 1)
        return np.linalg.norm(offset, axis=1) - radius
    if primitive.shape == "cylinder":
        radius, half_length = size
        d = np.stack([np.hypot(q[:, 0], q[:, 1]) - radius, np.abs(q[:, 2]) - half_length], 1)
        outside = np.linalg.norm(np.maximum(d, 0.0), axis=1)
        inside = np.minimum(d.max(axis=1), 0.0)
        return outside + inside
    raise ValueError(f"unknown shape {primitive.shape!r}")


def aabb(primitive: Primitive) -> tuple[np.ndarray, np.ndarray]:
    """The tight axis-aligned bounding box (lo, hi), each (3,), of a posed primitive."""
    rot = quat_to_matrix(primitive.quat)
    size = primitive.size
    if primitive.shape == "sphere":
        half = np.full(3, size[0])
    elif primitive.shape == "box":
        half = np.abs(rot) @ np.asarray(size)
    elif primitive.shape == "capsule":
        half = np.abs(rot[:, 2]) * size[1] + size[0]
    elif primitive.shape == "cylinder":
        axis = rot[:, 2]
        # A disc of radius r with unit normal a spans r * sqrt(1 - a_i^2) along world axis i.
        half = np.abs(axis) * size[1] + size[0] * np.sqrt(np.clip(1.0 - axis**2, 0.0, 1.0))
    else:
        raise ValueError(f"unknown shape {primitive.shape!r}")
    centre = np.asarray(primitive.pos, dtype=float)
    return centre - half, centre + half
