"""`CoalChecker`: the same sphere model checked by Pinocchio + coal, one configuration at a time.

The reference that tests hold the compiled `SphereChecker` against, and the checker OMPL's
baseline uses (as in the MBM figures). It implements `collision.validity.ValidityChecker` with
Pinocchio's own machinery wherever it has one: `addAllCollisionPairs` (pairs on different
joints), `removeCollisionPairs` with the SRDF, `computeCollisions` / `computeDistances`.
Obstacles are coal shapes fixed to the universe, paired with every robot sphere.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from picksim.planner.collision.environment import quat_to_matrix
from picksim.planner.collision.sphere_robot import (
    LinkSpheres,
    active_joint_names,
    excluded_link_pairs,
    held_configuration,
    link_table,
    load_sphere_urdf,
    sphere_robot_from_robot,
)
from picksim.robots.robot import Robot
from picksim.scenes.model import Primitive

if TYPE_CHECKING:
    from picksim.robots.sphere_model import SphereModel


def coal_shape(p: Primitive) -> coal.CollisionGeometry:
    """The coal shape of a primitive (coal takes full box sides and full lengths)."""
    if p.shape == "box":
        return coal.Box(*(2.0 * h for h in p.size))
    if p.shape == "sphere":
        return coal.Sphere(p.size[0])
    if p.shape == "capsule":
        return coal.Capsule(p.size[0], 2.0 * p.size[1])
    if p.shape == "cylinder":
        return coal.Cylinder(p.size[0], 2.0 * p.size[1])
    raise ValueError(f"obstacle {p.name!r}: unknown shape {p.shape!r}")


def remove_link_pairs(
    model: pin.Model, geom_model: pin.GeometryModel, pairs: set[frozenset[str]]
) -> None:
    """Drop the collision pairs whose two geometries' frames form one of `pairs`."""
    frame = [model.frames[o.parentFrame].name for o in geom_model.geometryObjects]
    # copy the indices first: the Python pairs are views into a vector that removal shifts
    found = [(cp.first, cp.second) for cp in geom_model.collisionPairs]
    for i, j in found:
        if frozenset((frame[i], frame[j])) in pairs:
            geom_model.removeCollisionPair(pin.CollisionPair(i, j))


class CoalChecker:
    """Validity by Pinocchio + coal for a model whose collision geometry is spheres."""

    def __init__(
        self,
        model: pin.Model,
        geom_model: pin.GeometryModel,
        obstacles: Sequence[Primitive] = (),
        active_joints: Sequence[str] | None = None,
        fixed_q: np.ndarray | None = None,
        margin: float = 0.0,
    ) -> None:
        """`geom_model`: the robot's spheres with their self-collision pairs already chosen."""
        self.model, self.geom_model = model, geom_model.copy()
        gm = self.geom_model
        n_robot = gm.ngeoms
        for p in obstacles:
            placement = pin.SE3(quat_to_matrix(p.quat), np.asarray(p.pos, dtype=float))
            gm.addGeometryObject(
                pin.GeometryObject(f"obstacle/{p.name}", 0, 0, placement, coal_shape(p))
            )
        for i in range(n_robot):
            for k in range(n_robot, gm.ngeoms):
                gm.addCollisionPair(pin.CollisionPair(i, k))
        self.data, self.geom_data = model.createData(), gm.createData()
        for request in self.geom_data.collisionRequests:
            request.security_margin = margin
        self.margin = float(margin)
        names = list(model.names[1:] if active_joints is None else active_joints)
        self._columns = np.array([model.joints[model.getJointId(n)].idx_q for n in names])
        self._q = pin.neutral(model) if fixed_q is None else np.array(fixed_q, dtype=float)
        self.n_checked = 0

    @classmethod
    def from_urdf(
        cls,
        urdf_path: str | Path,
        srdf_path: str | Path | None = None,
        ignore_pairs: Sequence[tuple[str, str]] = (),
        obstacles: Sequence[Primitive] = (),
        margin: float = 0.0,
    ) -> CoalChecker:
        """Self pairs: `addAllCollisionPairs`, then Pinocchio's `removeCollisionPairs` with the
        SRDF, then `ignore_pairs`."""
        model, geom_model = load_sphere_urdf(urdf_path)
        ignored = excluded_link_pairs(model, None, ignore_pairs)
        geom_model.addAllCollisionPairs()
        if srdf_path is not None:
            pin.removeCollisionPairs(model, geom_model, str(srdf_path))
        remove_link_pairs(model, geom_model, ignored)
        return cls(model, geom_model, obstacles, margin=margin)

    @classmethod
    def from_robot(
        cls,
        robot: Robot,
        sphere_model: SphereModel | LinkSpheres,
        obstacles: Sequence[Primitive] = (),
        active_joints: Sequence[str | int] | None = None,
        base_q: np.ndarray | None = None,
        margin: float = 0.0,
    ) -> CoalChecker:
        """picksim's robot, its spheres as coal spheres on their BODY frames; arguments and pair
        rules as in `SphereChecker.from_robot`."""
        model, geom_model = robot.model, pin.GeometryModel()
        for name, (centers, radii) in link_table(sphere_model).items():
            fid = model.getFrameId(name, pin.BODY)
            frame = model.frames[fid]
            for k, (c, r) in enumerate(zip(centers, radii)):
                placement = frame.placement * pin.SE3(np.eye(3), np.asarray(c, dtype=float))
                obj = pin.GeometryObject(f"{name}/{k}", frame.parentJoint, fid, placement,
                                         coal.Sphere(float(r)))  # fmt: skip
                geom_model.addGeometryObject(obj)
        geom_model.addAllCollisionPairs()
        described = sphere_robot_from_robot(robot, sphere_model, active_joints, base_q)
        remove_link_pairs(model, geom_model, set(described.excluded))
        names = active_joint_names(model, active_joints)
        fixed = held_configuration(robot, base_q)
        return cls(model, geom_model, obstacles, names, fixed, margin)

    @property
    def n_pairs(self) -> int:
        return len(self.geom_model.collisionPairs)

    @property
    def dof(self) -> int:
        return len(self._columns)

    @property
    def lower(self) -> np.ndarray:
        return self.model.lowerPositionLimit[self._columns]

    @property
    def upper(self) -> np.ndarray:
        return self.model.upperPositionLimit[self._columns]

    def _full(self, q: np.ndarray) -> np.ndarray | None:
        if q.shape != (self.dof,) or not np.all((self.lower <= q) & (q <= self.upper)):
            return None
        full = self._q.copy()
        full[self._columns] = q
        return full

    def _valid_one(self, q: np.ndarray) -> bool:
        full = self._full(q)
        if full is None:
            return False
        self.n_checked += 1
        args = (self.model, self.data, self.geom_model, self.geom_data, full, True)
        return not pin.computeCollisions(*args)

    def _rows(self, qs: np.ndarray) -> np.ndarray | None:
        qs = np.asarray(qs, dtype=float)
        return qs if qs.ndim == 2 and qs.shape[1] == self.dof else None

    def valid(self, qs: np.ndarray) -> np.ndarray:
        rows = self._rows(qs)
        if rows is None:
            return np.zeros(len(qs) if np.ndim(qs) else 1, dtype=bool)
        return np.array([self._valid_one(q) for q in rows], dtype=bool)

    def clearance(self, qs: np.ndarray) -> np.ndarray:
        """Smallest pair distance by `computeDistances` minus the margin; -inf if invalid input."""
        rows = self._rows(qs)
        if rows is None:
            return np.full(len(qs) if np.ndim(qs) else 1, -np.inf)
        out = np.full(len(rows), -np.inf)
        for n, q in enumerate(rows):
            full = self._full(q)
            if full is None:
                continue
            self.n_checked += 1
            pin.computeDistances(self.model, self.data, self.geom_model, self.geom_data, full)
            out[n] = min(r.min_distance for r in self.geom_data.distanceResults) - self.margin
        return out

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        """Every sample, `resolution` apart at most in max-norm, endpoints first then in order."""
        ra, rb = self._rows(a), self._rows(b)
        if ra is None or rb is None or len(ra) != len(rb):
            return np.zeros(len(a) if np.ndim(a) else 1, dtype=bool)
        out = np.zeros(len(ra), dtype=bool)
        for e, (qa, qb) in enumerate(zip(ra, rb)):
            span = np.max(np.abs(qb - qa))
            if not np.isfinite(span):
                continue
            segments = max(int(np.ceil(span / resolution)), 1)
            ts = np.concatenate([[0.0, 1.0], np.arange(1, segments) / segments])
            out[e] = all(self._valid_one(qa + t * (qb - qa)) for t in ts)
        return out
