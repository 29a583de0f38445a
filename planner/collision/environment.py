"""Obstacles as packed arrays for the compiled checker, built from `scenes.model.Primitive`s.

Each obstacle is a kind code, a world position, a world-from-local rotation matrix and three size
numbers (box: half extents; sphere: radius, 0, 0; capsule and cylinder: radius, half length along
local z, 0), following the scenes convention (quaternions w, x, y, z; MuJoCo sizes).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from picksim.scenes.geometry import quat_to_matrix as unit_quat_to_matrix
from picksim.scenes.model import SHAPES, Primitive

BOX, SPHERE, CAPSULE, CYLINDER = 0, 1, 2, 3
KIND_CODES: dict[str, int] = {
    "box": BOX,
    "sphere": SPHERE,
    "capsule": CAPSULE,
    "cylinder": CYLINDER,
}


@dataclass(frozen=True)
class Environment:
    """M obstacles: `kinds` (M,), `positions` (M, 3), `rotations` (M, 3, 3), `sizes` (M, 3);
    `reaches` (M,): radius of a sphere about `positions` that holds the obstacle (cheap pruning)."""

    names: tuple[str, ...]
    kinds: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    sizes: np.ndarray
    reaches: np.ndarray

    def __len__(self) -> int:
        return len(self.names)

    def subset(self, keep: np.ndarray) -> Environment:
        """The obstacles where `keep` (M,) is True."""
        names = tuple(n for n, k in zip(self.names, keep) if k)
        arrays = (self.kinds, self.positions, self.rotations, self.sizes, self.reaches)
        return Environment(names, *(a[keep] for a in arrays))


def quat_to_matrix(quat: Sequence[float]) -> np.ndarray:
    """Rotation matrix of a (w, x, y, z) quaternion (normalised here; zero is an error)."""
    q = np.asarray(quat, dtype=float)
    norm = np.linalg.norm(q)
    if q.shape != (4,) or not np.isfinite(norm) or norm < 1e-12:
        raise ValueError(f"quaternion must be 4 finite numbers, not all zero; got {quat}")
    return unit_quat_to_matrix(q / norm)


@lru_cache(maxsize=1 << 16)
def _packed(p: Primitive) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """One primitive's (kind, position, rotation, sizes), validated; memoised (primitives are
    frozen): the pick planner packs the same scene obstacles for every checker it builds."""
    if p.shape not in KIND_CODES:
        raise ValueError(f"obstacle {p.name!r}: unknown shape {p.shape!r}")
    size = np.asarray(p.size, dtype=float)
    if size.shape != (SHAPES[p.shape],) or not np.all(np.isfinite(size)) or np.any(size < 0):
        raise ValueError(f"obstacle {p.name!r}: {p.shape} needs {SHAPES[p.shape]} sizes >= 0")
    pos = np.asarray(p.pos, dtype=float)
    if pos.shape != (3,) or not np.all(np.isfinite(pos)):
        raise ValueError(f"obstacle {p.name!r}: position must be 3 finite numbers")
    padded = np.zeros(3)
    padded[: len(size)] = size
    return KIND_CODES[p.shape], pos, quat_to_matrix(p.quat), padded


_ROWS: dict[int, tuple[Primitive, np.ndarray]] = {}
"""id(primitive) -> (the primitive, its packed row): hashing a frozen dataclass hashes every
field again, and the pick planner packs the same static obstacles for every checker it
builds. The primitive is held, so its id is not reused while the row is cached."""
_ROWS_SIZE = 1 << 16


def _row(p: Primitive) -> np.ndarray:
    """One primitive as 16 floats: kind, position (3), rotation (9, row-major), sizes (3)."""
    try:
        kind, pos, rot, size = _packed(p)
    except TypeError:  # unhashable fields (e.g. lists from hand-made primitives)
        kind, pos, rot, size = _packed.__wrapped__(p)
    row = np.concatenate([[float(kind)], pos, rot.ravel(), size])
    if len(_ROWS) >= _ROWS_SIZE:
        _ROWS.clear()
    _ROWS[id(p)] = (p, row)
    return row


def environment_from_primitives(primitives: Sequence[Primitive]) -> Environment:
    """Pack primitives; raises ValueError naming the first malformed one."""
    n = len(primitives)
    get = _ROWS.get
    rows = [hit[1] if (hit := get(id(p))) is not None and hit[0] is p else _row(p)
            for p in primitives]  # fmt: skip
    rows = np.array(rows).reshape(n, 16)
    kinds = rows[:, 0].astype(np.int64)
    positions = rows[:, 1:4].copy()
    rotations = rows[:, 4:13].reshape(n, 3, 3).copy()
    sizes = rows[:, 13:16].copy()
    reaches = np.where(kinds == BOX, np.linalg.norm(sizes, axis=1), sizes[:, 0])
    reaches = np.where(kinds == CAPSULE, sizes[:, 0] + sizes[:, 1], reaches)
    reaches = np.where(kinds == CYLINDER, np.hypot(sizes[:, 0], sizes[:, 1]), reaches)
    names = tuple(p.name for p in primitives)
    return Environment(names, kinds, positions, rotations, sizes, reaches)


def points_clearance(points: np.ndarray, env: Environment) -> np.ndarray:
    """(K, 3) world points -> (K,) signed distance of each to the nearest obstacle of `env`
    (inf when it has none): the compiled kernels' per-shape formulas, in numpy, for the few
    points of a one-off question (where a released fruit falls, `planner.pick.drop`)."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if len(env) == 0:
        return np.full(len(pts), np.inf)
    return points_distances(pts, env).min(axis=1)


def points_distances(points: np.ndarray, env: Environment) -> np.ndarray:
    """(K, 3) world points -> (K, M) signed distance of each to each obstacle of `env`
    (`points_clearance` is its row minimum): for a question asked obstacle by obstacle (the
    held fruit that must come no closer to any one thing than it starts)."""
    pts = np.atleast_2d(np.asarray(points, dtype=float))
    if len(env) == 0:
        return np.zeros((len(pts), 0))
    # local[k, m] = R_m^T (p_k - c_m): the point in obstacle m's frame
    local = np.einsum("mji,kmj->kmi", env.rotations, pts[:, None, :] - env.positions[None])
    x, y, z = np.abs(local[..., 0]), np.abs(local[..., 1]), local[..., 2]
    s0, s1, s2 = env.sizes[:, 0], env.sizes[:, 1], env.sizes[:, 2]
    qx, qy, qz = x - s0, y - s1, np.abs(z) - s2
    box = np.sqrt(np.maximum(qx, 0) ** 2 + np.maximum(qy, 0) ** 2 + np.maximum(qz, 0) ** 2)
    box += np.minimum(np.maximum(qx, np.maximum(qy, qz)), 0)
    radial = np.hypot(x, y)
    sphere = np.sqrt(radial**2 + z**2) - s0
    dz = z - np.clip(z, -s1, s1)
    capsule = np.sqrt(radial**2 + dz**2) - s0
    dr, dzc = radial - s0, np.abs(z) - s1
    cylinder = np.hypot(np.maximum(dr, 0), np.maximum(dzc, 0)) + np.minimum(np.maximum(dr, dzc), 0)
    kinds = env.kinds[None]
    dist = np.select(
        [kinds == BOX, kinds == SPHERE, kinds == CAPSULE, kinds == CYLINDER],
        [box, sphere, capsule, cylinder],
        np.inf,
    )
    return dist
