"""Building blocks shared by the generators: typed parameters, the robot's start envelope, and a
layout that only accepts obstacles and fruit that keep their clearances.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np

from picksim.scenes.geometry import aabb, signed_distance
from picksim.scenes.model import BasePose, Bin, FloorBounds, Fruit, Primitive, Quat
from picksim.scenes.validate import SceneError

Param = float | int | str | bool

ENVELOPE_RADIUS = 0.55
"""The folded arm and the chassis (0.70 x 0.50 m) stay inside this cylinder around the start."""
ENVELOPE_HEIGHT = 1.5
"""Top of that cylinder (m)."""
ENVELOPE_MARGIN = 0.15
"""Every obstacle and fruit keeps this much more distance from the cylinder."""
KEEP_OUT_RADIUS = ENVELOPE_RADIUS + ENVELOPE_MARGIN
KEEP_OUT_HEIGHT = ENVELOPE_HEIGHT + ENVELOPE_MARGIN

FRUIT_GAP = 0.005
"""Default free space (m) between a generated fruit and anything else, so nothing touches at t=0."""


def make_params(cls: type, generator: str, given: dict[str, Any]) -> Any:
    """Build a generator's params dataclass from keyword values, strictly.

    Unknown names and wrong types raise SceneError; ints are accepted for float parameters and
    stored as floats, so `row_spacing=3` and `row_spacing=3.0` give the same scene bytes.
    """
    fields = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Param] = {}
    for key, value in given.items():
        if key not in fields:
            known = ", ".join(sorted(fields))
            raise SceneError(f"{generator}: unknown parameter {key!r} (known: {known})")
        kind = type(fields[key].default)
        ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value, ok = float(value), True
        if not ok:
            raise SceneError(
                f"{generator}: parameter {key!r} must be {kind.__name__}, got {value!r}"
            )
        values[key] = value
    params = cls(**values)
    for key, value in dataclasses.asdict(params).items():
        if isinstance(value, int | float) and not value >= 0:
            raise SceneError(f"{generator}: parameter {key!r} must be >= 0, got {value!r}")
    return params


def params_tuple(params: Any) -> tuple[tuple[str, Param], ...]:
    """The params dataclass as the sorted (key, value) pairs stored in `Scene.params`."""
    return tuple(sorted(dataclasses.asdict(params).items()))


def random_quat(rng: np.random.Generator) -> Quat:
    """A uniformly random unit quaternion."""
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    return (float(q[0]), float(q[1]), float(q[2]), float(q[3]))


def direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector at `azimuth` about z from +x and `elevation` above the horizontal."""
    c = math.cos(elevation)
    return np.array([c * math.cos(azimuth), c * math.sin(azimuth), math.sin(elevation)])


def vec3(v: np.ndarray) -> tuple[float, float, float]:
    """A numpy 3-vector as the plain float tuple the model stores (JSON-ready)."""
    return (float(v[0]), float(v[1]), float(v[2]))


class Layout:
    """A scene under construction that refuses anything breaking a clearance rule.

    Rules: everything lies inside the floor bounds, outside the robot's keep-out cylinder at the
    start pose, fruit are `FRUIT_GAP` clear of obstacles and other fruit, and obstacles added
    after fruit keep the same gap to them.
    """

    def __init__(self, floor: FloorBounds, start: BasePose) -> None:
        self.floor = floor
        self.start = start
        self.primitives: list[Primitive] = []
        self.fruit: list[Fruit] = []
        self.bins: list[Bin] = []
        self._lo = np.empty((0, 3))
        self._hi = np.empty((0, 3))

    def _box_allowed(self, lo: np.ndarray, hi: np.ndarray) -> bool:
        f = self.floor
        if lo[0] < f.xmin or lo[1] < f.ymin or hi[0] > f.xmax or hi[1] > f.ymax:
            return False
        if lo[2] >= KEEP_OUT_HEIGHT:
            return True
        start = np.array([self.start.x, self.start.y])
        nearest = np.clip(start, lo[:2], hi[:2])
        return bool(np.linalg.norm(nearest - start) >= KEEP_OUT_RADIUS)

    def _clear_of_fruit(self, primitive: Primitive, gap: float) -> bool:
        if not self.fruit:
            return True
        centres = np.array([f.pos for f in self.fruit])
        radii = np.array([f.radius for f in self.fruit])
        return bool(np.all(signed_distance(centres, primitive) - radii >= gap))

    def add(self, primitive: Primitive, fruit_gap: float = FRUIT_GAP) -> bool:
        """Add an obstacle if it keeps the rules; return whether it was added."""
        lo, hi = aabb(primitive)
        if not (self._box_allowed(lo, hi) and self._clear_of_fruit(primitive, fruit_gap)):
            return False
        self.primitives.append(primitive)
        self._lo = np.vstack([self._lo, lo])
        self._hi = np.vstack([self._hi, hi])
        return True

    def clearance(self, point: np.ndarray, within: float) -> float:
        """Distance from `point` to the nearest obstacle, or `within` if none is that close."""
        p = np.asarray(point, dtype=float)
        box_gap = np.linalg.norm(np.maximum(np.maximum(self._lo - p, p - self._hi), 0.0), axis=1)
        nearest = within
        for k in np.flatnonzero(box_gap < within):
            nearest = min(nearest, float(signed_distance(p[None], self.primitives[k])[0]))
        return nearest

    def add_fruit(self, fruit: Fruit, gap: float = FRUIT_GAP) -> bool:
        """Add a fruit if it keeps the rules (and sits above the floor); return whether it was."""
        c = np.asarray(fruit.pos)
        r = fruit.radius
        if c[2] - r < gap or not self._box_allowed(c - r, c + r):
            return False
        if self.clearance(c, within=r + gap + 1.0) < r + gap:
            return False
        for other in self.fruit:
            if math.dist(other.pos, fruit.pos) < other.radius + r + gap:
                return False
        self.fruit.append(fruit)
        return True

    def add_bin(self, b: Bin) -> bool:
        """Add a floor bin if it keeps the rules and its box is clear of obstacles and fruit."""
        lo = np.asarray(b.pos) - b.half_extents
        hi = np.asarray(b.pos) + b.half_extents
        box = Primitive(name=b.name, shape="box", size=b.half_extents, pos=b.pos)
        touches = np.any(np.all(self._lo <= hi, axis=1) & np.all(self._hi >= lo, axis=1))
        if touches or not (self._box_allowed(lo, hi) and self._clear_of_fruit(box, FRUIT_GAP)):
            return False
        self.bins.append(b)
        return True
