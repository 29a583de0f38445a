"""`SphereChecker`: the compiled validity checker (robot as spheres, world as primitives).

Implements `collision.validity.ValidityChecker`. One compiled call per batch: joint limits, FK of
all spheres, then exact sphere distances against obstacles and non-excluded self pairs, pruned
by bounding spheres of a few spheres each (`collision.sphere_batch`, `collision.sphere_collision`).
Rows that are not finite or not inside the joint limits are invalid (clearance -inf); a batch of
the wrong shape is all invalid. `n_checked` counts the configurations evaluated (rows asked
about, edge samples visited): planner statistics.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from picksim.planner.collision.environment import Environment, environment_from_primitives
from picksim.planner.collision.sphere_batch import distance_one, distances, edges, pack_model
from picksim.planner.collision.sphere_collision import obstacle_distance, self_pairs
from picksim.planner.collision.sphere_kinematics import sphere_positions
from picksim.planner.collision.sphere_models import edges_all, valid_rows
from picksim.planner.collision.sphere_robot import (
    LinkSpheres,
    SphereRobot,
    sphere_robot_from_robot,
    sphere_robot_from_urdf,
)
from picksim.planner.collision.validity import AllOf
from picksim.robots.robot import Robot
from picksim.scenes.model import Primitive

if TYPE_CHECKING:
    from picksim.robots.sphere_model import SphereModel


def _rows(qs: np.ndarray, dof: int) -> np.ndarray | None:
    """qs as a contiguous (N, dof) float array, or None when it is not one."""
    qs = np.asarray(qs, dtype=float)
    if qs.ndim == 2 and qs.shape[1] == dof:
        return np.ascontiguousarray(qs)
    return None


class SphereChecker:
    """Validity of configurations of a sphere-model robot among analytic obstacles."""

    def __init__(self, robot: SphereRobot, environment: Environment, margin: float = 0.0) -> None:
        if not np.isfinite(margin) or margin < 0:
            raise ValueError(f"margin must be a finite number >= 0, got {margin}")
        self.robot, self.environment, self.margin = robot, environment, float(margin)
        packed = pack_model(robot, environment, self.margin)
        self.groups, self.reachable, self._floats, self._ints = packed
        self.n_checked = 0

    @classmethod
    def from_urdf(
        cls,
        urdf_path: str | Path,
        srdf_path: str | Path | None = None,
        ignore_pairs: Sequence[tuple[str, str]] = (),
        obstacles: Sequence[Primitive] = (),
        margin: float = 0.0,
    ) -> SphereChecker:
        """A URDF whose collision geometry is spheres; self pairs = all link pairs on different
        joints minus the SRDF's disabled pairs and `ignore_pairs`."""
        robot = sphere_robot_from_urdf(urdf_path, srdf_path, ignore_pairs)
        return cls(robot, environment_from_primitives(obstacles), margin)

    @classmethod
    def from_robot(
        cls,
        robot: Robot,
        sphere_model: SphereModel | LinkSpheres,
        obstacles: Sequence[Primitive] = (),
        active_joints: Sequence[str | int] | None = None,
        base_q: np.ndarray | None = None,
        margin: float = 0.0,
    ) -> SphereChecker:
        """picksim's robot with its per-link sphere model. `active_joints` (names or indices
        into the configuration; default all) are the checker's columns, in that order; the
        other joints stay at `base_q` (a full configuration). Self pairs: all link pairs but
        parent/child ones and the UR5 SRDF's disabled pairs."""
        spheres = sphere_robot_from_robot(robot, sphere_model, active_joints, base_q)
        return cls(spheres, environment_from_primitives(obstacles), margin)

    def with_obstacles(self, obstacles: Sequence[Primitive]) -> SphereChecker:
        """The same robot in another world (no URDF parsing, no recompilation)."""
        return SphereChecker(self.robot, environment_from_primitives(obstacles), self.margin)

    @property
    def dof(self) -> int:
        return self.robot.chain.dof

    @property
    def lower(self) -> np.ndarray:
        return self.robot.chain.lower

    @property
    def upper(self) -> np.ndarray:
        return self.robot.chain.upper

    def _rows(self, qs: np.ndarray) -> np.ndarray | None:
        return _rows(qs, self.dof)

    def _distances(self, qs: np.ndarray, best: float) -> np.ndarray:
        rows = self._rows(qs)
        if rows is None:
            return np.full(len(qs) if np.ndim(qs) else 1, -np.inf)
        out = np.empty(len(rows))
        distances(rows, self._floats, self._ints, best, out)
        self.n_checked += len(rows)
        return out

    def valid(self, qs: np.ndarray) -> np.ndarray:
        """qs (N, dof) -> (N,) bool: finite, inside the joint limits and collision-free."""
        return self._distances(qs, 0.0) >= 0.0

    def valid_one(self, q: np.ndarray) -> bool:
        """One configuration (dof,) -> bool; the cheapest call for a single query."""
        q = np.ascontiguousarray(q, dtype=float)
        if q.shape != (self.dof,):
            return False
        self.n_checked += 1
        return distance_one(q, self._floats, self._ints) >= 0.0

    def clearance(self, qs: np.ndarray) -> np.ndarray:
        """qs (N, dof) -> (N,) smallest signed distance (m) minus the margin; -inf when invalid
        input (not finite, outside the limits, wrong shape)."""
        return self._distances(qs, np.inf)

    def contacts(self, q: np.ndarray) -> list[tuple[str, str, float]]:
        """What makes configuration q (dof,) invalid, for diagnosis (not a hot path): every
        (link, link or obstacle, signed distance minus margin) below zero, deepest first."""
        robot, env = self.robot, self.environment
        spheres = robot.spheres
        world = sphere_positions(robot.chain, spheres, np.asarray(q, dtype=float)[None])[0]
        links = [spheres.link_names[k] for k in spheres.link]
        found = {}
        for i, j in self_pairs(spheres, robot.excluded):
            d = np.linalg.norm(world[i] - world[j]) - spheres.radii[i] - spheres.radii[j]
            key = (links[i], links[j])
            found[key] = min(found.get(key, np.inf), d - self.margin)
        arrays = (env.kinds, env.positions, env.rotations, env.sizes)
        for i in range(len(spheres)):
            for m, name in enumerate(env.names):
                d = obstacle_distance(world, i, m, *arrays) - spheres.radii[i] - self.margin
                found[(links[i], name)] = min(found.get((links[i], name), np.inf), d)
        return sorted(
            ((a, b, float(d)) for (a, b), d in found.items() if d < 0), key=lambda t: t[2]
        )

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        """a, b (N, dof) -> (N,) bool: every sample of each segment, at most `resolution` apart in
        max-norm (endpoints included), is valid."""
        if not (np.isfinite(resolution) and resolution > 0):
            raise ValueError(f"resolution must be a finite number > 0, got {resolution}")
        ra, rb = self._rows(a), self._rows(b)
        if ra is None or rb is None or len(ra) != len(rb):
            return np.zeros(len(a) if np.ndim(a) else 1, dtype=bool)
        out = np.empty(len(ra), dtype=bool)
        self.n_checked += edges(ra, rb, float(resolution), self._floats, self._ints, out)
        return out


def packed_models(checker: object) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """What compiled code needs to check configurations as `checker` does, when it is a
    `SphereChecker` or an `AllOf` of them (nested): every model's two packed arrays,
    concatenated, with the offsets where each model starts (floats, ints, float offsets, int
    offsets). None when some part is another kind of checker or the joint counts differ."""
    leaves: list[SphereChecker] = []
    todo = [checker]
    while todo:
        c = todo.pop(0)
        if isinstance(c, SphereChecker):
            leaves.append(c)
        elif isinstance(c, AllOf):
            todo[:0] = list(c.checkers)
        else:
            return None
    if any(c.dof != leaves[0].dof for c in leaves):
        return None
    floats = [c._floats for c in leaves]
    ints = [c._ints for c in leaves]
    foffs = np.cumsum([0, *map(len, floats)]).astype(np.int64)
    ioffs = np.cumsum([0, *map(len, ints)]).astype(np.int64)
    return np.concatenate(floats), np.concatenate(ints), foffs, ioffs


class PackedModels:
    """Several sphere models answered together (`AllOf`'s compiled path): `packed_models`'
    arrays and the kernels over them (`sphere_models.valid_rows`, `edges_all`). Each method
    returns None for input it does not take (wrong shape, a resolution that is not > 0): the
    caller then asks the checkers in turn, which answer or raise as they do."""

    def __init__(self, packed: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray], dof: int):
        self.packed, self.dof = packed, dof

    @classmethod
    def of(cls, checker: object) -> PackedModels | None:
        packed = packed_models(checker)
        return None if packed is None else cls(packed, checker.dof)

    def valid(self, qs: np.ndarray) -> np.ndarray | None:
        rows = _rows(qs, self.dof)
        if rows is None:
            return None
        out = np.empty(len(rows), dtype=bool)
        valid_rows(rows, *self.packed, out)
        return out

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray | None:
        ra, rb = _rows(a, self.dof), _rows(b, self.dof)
        if ra is None or rb is None or len(ra) != len(rb):
            return None
        if not (np.isfinite(resolution) and resolution > 0):
            return None
        out = np.empty(len(ra), dtype=bool)
        edges_all(ra, rb, float(resolution), *self.packed, out)
        return out
