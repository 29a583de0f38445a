"""The contract between planners and collision checking: batched validity of configurations.

Planners only see this protocol, so a checker can be swapped (compiled sphere checker, a
Pinocchio + coal reference, a MuJoCo-backed one in sim/) without touching search code.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

DEFAULT_EDGE_RESOLUTION_RAD = 0.005
"""Final paths are re-checked at this joint-space step (max-norm), per the MBM convention."""


class ValidityChecker(Protocol):
    """Validity of joint configurations for one robot in one fixed environment."""

    @property
    def dof(self) -> int: ...

    @property
    def lower(self) -> np.ndarray: ...

    @property
    def upper(self) -> np.ndarray: ...

    def valid(self, qs: np.ndarray) -> np.ndarray:
        """qs (N, dof) -> (N,) bool: inside joint limits and collision-free (env and self)."""
        ...

    def clearance(self, qs: np.ndarray) -> np.ndarray:
        """qs (N, dof) -> (N,) smallest signed distance (m) between the robot's spheres and the
        environment or a non-excluded self pair; negative = penetration."""
        ...

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        """a, b (N, dof) -> (N,) bool: every configuration on each straight segment a->b,
        sampled so consecutive samples are at most `resolution` apart in max-norm
        (endpoints included), is valid."""
        ...


class AllOf:
    """Valid where every one of several checkers (same joints) says valid: e.g. the arm among
    the world's obstacles and, with other spheres, against one part of the robot itself."""

    def __init__(self, first: ValidityChecker, *rest: ValidityChecker) -> None:
        self.checkers = (first, *rest)
        self._fused = None  # the compiled models (`sphere_checker.PackedModels`), once asked for

    def _compiled(self):
        """When every checker is a `SphereChecker` (nested AllOfs too), their
        `sphere_checker.PackedModels`: one compiled call then answers for all of them, with
        the verdicts of the checkers in turn (a planner's many small batches paid ~4 Python
        calls each). None otherwise."""
        if self._fused is None:
            from picksim.planner.collision.sphere_checker import PackedModels  # builds on this

            self._fused = PackedModels.of(self) or False
        return self._fused or None

    @property
    def dof(self) -> int:
        return self.checkers[0].dof

    @property
    def environment(self):
        """The first checker's obstacles (where it has them)."""
        return self.checkers[0].environment

    @property
    def lower(self) -> np.ndarray:
        return self.checkers[0].lower

    @property
    def upper(self) -> np.ndarray:
        return self.checkers[0].upper

    def valid(self, qs: np.ndarray) -> np.ndarray:
        qs = np.atleast_2d(qs)
        fused = self._compiled()
        out = fused.valid(qs) if fused is not None else None
        if out is not None:
            return out
        ok = self.checkers[0].valid(qs)
        for c in self.checkers[1:]:
            if ok.any():
                ok[ok] = c.valid(qs[ok])
        return ok

    def clearance(self, qs: np.ndarray) -> np.ndarray:
        qs = np.atleast_2d(qs)
        return np.min([c.clearance(qs) for c in self.checkers], axis=0)

    def edges_valid(self, a: np.ndarray, b: np.ndarray, resolution: float) -> np.ndarray:
        a, b = np.atleast_2d(a), np.atleast_2d(b)
        fused = self._compiled()
        out = fused.edges_valid(a, b, resolution) if fused is not None else None
        if out is not None:
            return out
        ok = self.checkers[0].edges_valid(a, b, resolution)
        for c in self.checkers[1:]:
            if ok.any():
                ok[ok] = c.edges_valid(a[ok], b[ok], resolution)
        return ok
