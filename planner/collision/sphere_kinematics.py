"""A robot's kinematic tree and collision spheres as packed arrays, and compiled batched FK.

The tree is read once from a Pinocchio model; afterwards configurations never pass through
Pinocchio or Python objects, so thousands of them can be posed per millisecond. Joint indices are
Pinocchio's (0 = universe, parents before children). Only 1-dof revolute and prismatic joints
(about x, y, z or an arbitrary axis) are supported. Joints that are not planned over are held at
fixed values, so a 9-joint mobile manipulator can be planned as a 6-dof arm.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numba as nb
import numpy as np
import pinocchio as pin

REVOLUTE, PRISMATIC, REVOLUTE_X, REVOLUTE_Y, REVOLUTE_Z = 0, 1, 2, 3, 4
"""Joint kinds; the axis-aligned revolute ones turn two columns instead of a full product."""
_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}
_ALIGNED = {f"JointModelP{a}": (PRISMATIC, axis) for a, axis in _AXES.items()}
_ALIGNED |= {f"JointModelR{a}": (REVOLUTE_X + k, _AXES[a]) for k, a in enumerate("XYZ")}


@dataclass(frozen=True)
class Chain:
    """A kinematic tree: joint j moves about `axes[j]` after `rotations[j], translations[j]`
    (its placement in the parent joint's frame). Joint j reads configuration column `q_index[j]`,
    or stays at `q_fixed[j]` when that is -1; `lower`/`upper` bound the active columns."""

    joint_names: tuple[str, ...]
    parents: np.ndarray
    rotations: np.ndarray
    translations: np.ndarray
    axes: np.ndarray
    kinds: np.ndarray
    q_index: np.ndarray
    q_fixed: np.ndarray
    lower: np.ndarray
    upper: np.ndarray

    @property
    def dof(self) -> int:
        return len(self.lower)

    def packed(self) -> tuple[np.ndarray, ...]:
        """The arrays the compiled kernels take, in their order."""
        return (
            self.parents,
            self.rotations,
            self.translations,
            self.axes,
            self.kinds,
            self.q_index,
            self.q_fixed,
        )


@dataclass(frozen=True)
class Spheres:
    """Collision spheres: sphere i is rigidly attached to joint `joint[i]` at `centers[i]` (in that
    joint's frame) and belongs to link `link_names[link[i]]`."""

    link_names: tuple[str, ...]
    link: np.ndarray
    joint: np.ndarray
    centers: np.ndarray
    radii: np.ndarray

    def __len__(self) -> int:
        return len(self.radii)


def _joint_kind_axis(name: str, joint: pin.JointModel) -> tuple[int, tuple[float, ...]]:
    short = joint.shortname()
    if short in _ALIGNED:
        return _ALIGNED[short]
    if short in ("JointModelRevoluteUnaligned", "JointModelPrismaticUnaligned"):
        axis = np.asarray(joint.extract().axis, dtype=float)
        if abs(np.linalg.norm(axis) - 1.0) > 1e-9:  # Pinocchio assumes it too
            raise ValueError(f"joint {name!r} has a non-unit axis {axis}")
        return (REVOLUTE if "Revolute" in short else PRISMATIC), tuple(axis)
    raise ValueError(f"joint {name!r} is a {short}: only 1-dof revolute/prismatic is supported")


def chain_from_model(
    model: pin.Model,
    active_joints: Sequence[str] | None = None,
    fixed_q: np.ndarray | None = None,
) -> Chain:
    """The tree of `model`; `active_joints` (default: all, in model order) become the
    configuration columns in the order given, the others stay at their value in `fixed_q`
    (a full model configuration; default: the neutral one)."""
    names = tuple(model.names)
    active = list(names[1:] if active_joints is None else active_joints)
    unknown = [a for a in active if a not in names[1:]]
    if unknown or len(set(active)) != len(active):
        raise ValueError(f"active joints must be distinct joints of the model; bad: {unknown}")
    fixed = pin.neutral(model) if fixed_q is None else np.asarray(fixed_q, dtype=float)
    if fixed.shape != (model.nq,):
        raise ValueError(f"fixed_q must have shape ({model.nq},), got {fixed.shape}")
    n = model.njoints
    kinds, axes = np.zeros(n, np.int64), np.zeros((n, 3))
    q_index, q_fixed = np.full(n, -1, np.int64), np.zeros(n)
    for j in range(1, n):
        kinds[j], axes[j] = _joint_kind_axis(names[j], model.joints[j])
        q_fixed[j] = fixed[model.joints[j].idx_q]
        if names[j] in active:
            q_index[j] = active.index(names[j])
    columns = [model.joints[model.getJointId(a)].idx_q for a in active]
    placements = model.jointPlacements
    return Chain(
        joint_names=names,
        parents=np.array(model.parents, dtype=np.int64),
        rotations=np.array([placements[j].rotation for j in range(n)]),
        translations=np.array([placements[j].translation for j in range(n)]),
        axes=axes,
        kinds=kinds,
        q_index=q_index,
        q_fixed=q_fixed,
        lower=model.lowerPositionLimit[columns].copy(),
        upper=model.upperPositionLimit[columns].copy(),
    )


def spheres_from_geometry(model: pin.Model, geom_model: pin.GeometryModel) -> Spheres:
    """Every geometry of `geom_model` (all must be coal spheres), named by its parent frame."""
    link_names: list[str] = []
    link, joint, centers, radii = [], [], [], []
    for obj in geom_model.geometryObjects:
        if type(obj.geometry).__name__ != "Sphere":
            kind = type(obj.geometry).__name__
            raise ValueError(f"geometry {obj.name!r} is a {kind}; only spheres are supported")
        frame = model.frames[obj.parentFrame].name
        if frame not in link_names:
            link_names.append(frame)
        link.append(link_names.index(frame))
        joint.append(obj.parentJoint)
        centers.append(obj.placement.translation)
        radii.append(obj.geometry.radius)
    return _spheres(link_names, link, joint, centers, radii)


def spheres_from_links(
    model: pin.Model, links: Mapping[str, tuple[np.ndarray, np.ndarray]]
) -> Spheres:
    """Spheres given per link as (centres (k, 3) in the link's BODY frame, radii (k,))."""
    link_names, link, joint, centers, radii = [], [], [], [], []
    for name, (c, r) in links.items():
        frame = _body_frame(model, name)
        c = np.asarray(c, dtype=float).reshape(-1, 3)
        r = np.asarray(r, dtype=float).reshape(-1)
        if len(c) != len(r) or np.any(r <= 0):
            raise ValueError(f"link {name!r}: need as many centres as positive radii")
        link_names.append(name)
        for ci, ri in zip(c, r):
            link.append(len(link_names) - 1)
            joint.append(frame.parentJoint)
            centers.append(frame.placement.act(ci))
            radii.append(ri)
    return _spheres(link_names, link, joint, centers, radii)


def _spheres(link_names, link, joint, centers, radii) -> Spheres:
    return Spheres(
        link_names=tuple(link_names),
        link=np.array(link, dtype=np.int64),
        joint=np.array(joint, dtype=np.int64),
        centers=np.array(centers, dtype=float).reshape(-1, 3),
        radii=np.array(radii, dtype=float),
    )


def _body_frame(model: pin.Model, name: str) -> pin.Frame:
    fid = model.getFrameId(name, pin.BODY)
    if fid >= model.nframes:
        raise ValueError(f"link {name!r} is not a BODY frame of model {model.name!r}")
    return model.frames[fid]


@nb.njit(cache=True)
def joint_poses(q, parents, rotations, translations, axes, kinds, q_index, q_fixed, rot, pos):
    """World rotation `rot[j]` (3, 3) and position `pos[j]` (3,) of every joint for one
    configuration `q` (dof,); joint 0 is the world. Scalar code with plain indexing: no
    allocation and no array views (each view costs reference counting) in the hot loop."""
    for a in range(3):
        pos[0, a] = 0.0
        for b in range(3):
            rot[0, a, b] = 1.0 if a == b else 0.0
    for j in range(1, len(parents)):
        p = parents[j]
        v = q[q_index[j]] if q_index[j] >= 0 else q_fixed[j]
        ax, ay, az = axes[j, 0], axes[j, 1], axes[j, 2]
        lx, ly, lz = translations[j, 0], translations[j, 1], translations[j, 2]
        if kinds[j] == PRISMATIC:  # the joint slides along its axis, in the placed frame
            lx += v * (rotations[j, 0, 0] * ax + rotations[j, 0, 1] * ay + rotations[j, 0, 2] * az)
            ly += v * (rotations[j, 1, 0] * ax + rotations[j, 1, 1] * ay + rotations[j, 1, 2] * az)
            lz += v * (rotations[j, 2, 0] * ax + rotations[j, 2, 1] * ay + rotations[j, 2, 2] * az)
        for a in range(3):
            r0, r1, r2 = rot[p, a, 0], rot[p, a, 1], rot[p, a, 2]
            pos[j, a] = pos[p, a] + r0 * lx + r1 * ly + r2 * lz
            for b in range(3):
                rot[j, a, b] = (
                    r0 * rotations[j, 0, b] + r1 * rotations[j, 1, b] + r2 * rotations[j, 2, b]
                )
        if kinds[j] == PRISMATIC:
            continue
        sin, cos = sincos(v)
        if kinds[j] == REVOLUTE:
            _rotate_columns(rot, j, ax, ay, az, cos, sin)
        else:  # about x: columns (1, 2) turn; about y: (2, 0); about z: (0, 1)
            u = (kinds[j] - REVOLUTE_X + 1) % 3
            _turn_columns(rot, j, u, (u + 1) % 3, cos, sin)


# fdlibm's minimax polynomials for sin and cos on [-pi/4, pi/4] (error below 1 ulp there), and
# pi/2 split in two for an exact-enough range reduction at joint-angle magnitudes.
_SIN = (
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
)
_COS = (
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
)
_PIO2_HI, _PIO2_LO, _TWO_OVER_PI = 1.57079632673412561417, 6.07710050650619224932e-11, 2 / np.pi


@nb.njit(cache=True)
def sincos(x):
    """(sin x, cos x) to ~1e-16, about 6x faster than two libm calls (which dominated FK)."""
    k = np.floor(x * _TWO_OVER_PI + 0.5)
    r = (x - k * _PIO2_HI) - k * _PIO2_LO
    z = r * r
    s = r + r * z * (
        _SIN[0] + z * (_SIN[1] + z * (_SIN[2] + z * (_SIN[3] + z * (_SIN[4] + z * _SIN[5]))))
    )
    c = (
        1.0
        - 0.5 * z
        + z
        * z
        * (_COS[0] + z * (_COS[1] + z * (_COS[2] + z * (_COS[3] + z * (_COS[4] + z * _COS[5])))))
    )
    quadrant = int(k) & 3  # branch-free from here: random quadrants defeat branch prediction
    swap = float(quadrant & 1)
    sign_sin = 1.0 - float(quadrant & 2)
    sign_cos = 1.0 - 2.0 * float(((quadrant + 1) >> 1) & 1)
    return sign_sin * (swap * c + (1.0 - swap) * s), sign_cos * (swap * s + (1.0 - swap) * c)


@nb.njit(cache=True)
def _rotate_columns(rot, j, ax, ay, az, c, s):
    """rot[j] <- rot[j] @ R(axis, angle) (Rodrigues), in place."""
    t = 1.0 - c
    m00, m01, m02 = c + ax * ax * t, ax * ay * t - az * s, ax * az * t + ay * s
    m10, m11, m12 = ay * ax * t + az * s, c + ay * ay * t, ay * az * t - ax * s
    m20, m21, m22 = az * ax * t - ay * s, az * ay * t + ax * s, c + az * az * t
    for a in range(3):
        r0, r1, r2 = rot[j, a, 0], rot[j, a, 1], rot[j, a, 2]
        rot[j, a, 0] = r0 * m00 + r1 * m10 + r2 * m20
        rot[j, a, 1] = r0 * m01 + r1 * m11 + r2 * m21
        rot[j, a, 2] = r0 * m02 + r1 * m12 + r2 * m22


@nb.njit(cache=True)
def _turn_columns(rot, j, u, w, c, s):
    """rot[j] <- rot[j] @ (rotation about the axis normal to columns u, w)."""
    for a in range(3):
        cu, cw = rot[j, a, u], rot[j, a, w]
        rot[j, a, u] = c * cu + s * cw
        rot[j, a, w] = c * cw - s * cu


@nb.njit(cache=True)
def place_points(rot, pos, joint, local, out):
    """World positions `out` (k, 3) of points given in their joints' frames."""
    for i in range(len(joint)):
        j, c0, c1, c2 = joint[i], local[i, 0], local[i, 1], local[i, 2]
        for a in range(3):
            out[i, a] = pos[j, a] + rot[j, a, 0] * c0 + rot[j, a, 1] * c1 + rot[j, a, 2] * c2


@nb.njit(cache=True)
def _batch_points(qs, chain, joint, local):
    n_joints = len(chain[0])
    rot, pos = np.empty((n_joints, 3, 3)), np.empty((n_joints, 3))
    out = np.empty((len(qs), len(joint), 3))
    for n in range(len(qs)):
        joint_poses(qs[n], *chain, rot, pos)
        place_points(rot, pos, joint, local, out[n])
    return out


def sphere_positions(chain: Chain, spheres: Spheres, qs: np.ndarray) -> np.ndarray:
    """World centres (N, S, 3) of all spheres for configurations `qs` (N, dof)."""
    qs = np.ascontiguousarray(qs, dtype=float).reshape(-1, chain.dof)
    return _batch_points(qs, chain.packed(), spheres.joint, spheres.centers)
