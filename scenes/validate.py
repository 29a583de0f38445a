"""Value checks on a Scene: each problem becomes one line naming the field path and what is wrong.

`scenes.io` checks the JSON structure (types, fields, vector lengths) while reading; this module
checks the values of a well-typed Scene, whether read from a file or built in Python.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from picksim.scenes.geometry import signed_distance
from picksim.scenes.model import (
    KINDS,
    SHAPES,
    FloorBounds,
    Fruit,
    Heightfield,
    Primitive,
    Quat,
    Scene,
)

SCHEMA_VERSION = 1
"""The scene file version this code reads and writes."""

QUAT_TOLERANCE = 1e-6
"""Quaternions whose norm is within this of 1 are normalised; others are rejected."""

OVERLAP_TOLERANCE = 0.002
"""How far (m) a fruit may dip into an obstacle or another fruit: fruit hang next to branches."""

MIN_BIN_HALF_EXTENT = 0.02
"""Bins are open boxes with walls: smaller half extents (m) leave no room inside."""

MAX_STEM_LENGTH = 0.10
"""The stem anchor may lie at most this far (m) outside the fruit's surface."""


class SceneError(ValueError):
    """A scene (file, dict or object) is malformed; the message is one line naming the field."""


def validate_scene(scene: Scene) -> Scene:
    """Check every value of `scene`; return it with near-unit quaternions normalised.

    Raises SceneError at the first problem found.
    """
    for f in dataclasses.fields(scene):
        if f.name == "params":
            for key, value in scene.params:
                _check_finite(value, f"params.{key}")
        else:
            _check_finite(getattr(scene, f.name), f.name)
    check_schema_version(scene.schema_version)
    if not scene.name:
        _fail("name", "must not be empty")
    if scene.seed < 0:
        _fail("seed", f"must be >= 0, got {scene.seed}")
    _check_floor(scene.floor)
    _check_base_start(scene)
    primitives = tuple(
        _checked_primitive(p, f"primitives[{i}]") for i, p in enumerate(scene.primitives)
    )
    for i, fruit in enumerate(scene.fruit):
        _check_fruit_values(fruit, f"fruit[{i}]")
    for i, b in enumerate(scene.bins):
        _check_name(b.name, f"bins[{i}].name")
        for k, v in enumerate(b.half_extents):
            if not v >= MIN_BIN_HALF_EXTENT:
                _fail(
                    f"bins[{i}].half_extents[{k}]", f"must be >= {MIN_BIN_HALF_EXTENT}, got {v!r}"
                )
    _check_unique_names(scene)
    if scene.terrain is not None:
        _check_terrain(scene.terrain, scene.floor)
    _check_fruit_clearance(scene.fruit, primitives, on_terrain=scene.terrain is not None)
    if primitives != scene.primitives:
        scene = dataclasses.replace(scene, primitives=primitives)
    return scene


def check_schema_version(version: int) -> None:
    """Reject files of another schema version before reading their fields."""
    if version != SCHEMA_VERSION:
        _fail(
            "schema_version", f"unsupported version {version} (this picksim reads {SCHEMA_VERSION})"
        )


def _fail(path: str, problem: str) -> None:
    raise SceneError(f"{path}: {problem}")


def _check_finite(value: object, path: str) -> None:
    """Every float anywhere in the scene must be finite (JSON allows NaN and Infinity tokens)."""
    if isinstance(value, float):
        if not math.isfinite(value):
            _fail(path, f"must be finite, got {value!r}")
    elif isinstance(value, tuple):
        for i, item in enumerate(value):
            _check_finite(item, f"{path}[{i}]")
    elif dataclasses.is_dataclass(value):
        for f in dataclasses.fields(value):
            _check_finite(getattr(value, f.name), f"{path}.{f.name}")


def _check_name(name: str, path: str) -> None:
    if not name:
        _fail(path, "must not be empty")
    if "/" in name:
        _fail(path, f"{name!r} must not contain '/' (reserved for MuJoCo name prefixes)")


def _check_positive(values: tuple[float, ...], path: str) -> None:
    for i, v in enumerate(values):
        if not v > 0:
            _fail(f"{path}[{i}]", f"must be > 0, got {v!r}")


def _check_floor(floor: FloorBounds) -> None:
    if not floor.xmin < floor.xmax:
        _fail("floor", f"xmin ({floor.xmin!r}) must be < xmax ({floor.xmax!r})")
    if not floor.ymin < floor.ymax:
        _fail("floor", f"ymin ({floor.ymin!r}) must be < ymax ({floor.ymax!r})")


def _check_base_start(scene: Scene) -> None:
    f, b = scene.floor, scene.base_start
    if not (f.xmin <= b.x <= f.xmax and f.ymin <= b.y <= f.ymax):
        _fail(
            "base_start",
            f"({b.x!r}, {b.y!r}) is outside the floor bounds "
            f"x [{f.xmin!r}, {f.xmax!r}], y [{f.ymin!r}, {f.ymax!r}]",
        )


def _checked_primitive(p: Primitive, path: str) -> Primitive:
    _check_name(p.name, f"{path}.name")
    if p.shape not in SHAPES:
        _fail(f"{path}.shape", f"unknown shape {p.shape!r} (expected one of: {', '.join(SHAPES)})")
    if p.kind not in KINDS:
        _fail(f"{path}.kind", f"unknown kind {p.kind!r} (expected one of: {', '.join(KINDS)})")
    if len(p.size) != SHAPES[p.shape]:
        _fail(f"{path}.size", f"a {p.shape} needs {SHAPES[p.shape]} numbers, got {len(p.size)}")
    _check_positive(p.size, f"{path}.size")
    quat = _unit_quat(p.quat, f"{path}.quat")
    return p if quat == p.quat else dataclasses.replace(p, quat=quat)


def _unit_quat(quat: Quat, path: str) -> Quat:
    norm = math.sqrt(sum(v * v for v in quat))
    if abs(norm - 1.0) > QUAT_TOLERANCE:
        _fail(path, f"not a unit quaternion (norm {norm:.6g}, tolerance {QUAT_TOLERANCE:g})")
    if abs(norm - 1.0) <= 4 * np.finfo(float).eps:
        return quat  # already unit to float precision: keep it bit for bit (exact round trips)
    w, x, y, z = (v / norm for v in quat)
    return (w, x, y, z)


def _check_fruit_values(fruit: Fruit, path: str) -> None:
    _check_name(fruit.name, f"{path}.name")
    if not fruit.radius > 0:
        _fail(f"{path}.radius", f"must be > 0, got {fruit.radius!r}")
    if not fruit.mass_kg > 0:
        _fail(f"{path}.mass_kg", f"must be > 0, got {fruit.mass_kg!r}")
    if not fruit.detach_force_n >= 0:
        _fail(f"{path}.detach_force_n", f"must be >= 0, got {fruit.detach_force_n!r}")
    stem = math.dist(fruit.pos, fruit.stem_anchor)
    if stem > fruit.radius + MAX_STEM_LENGTH:
        _fail(
            f"{path}.stem_anchor",
            f"{stem:.3f} m from the fruit centre, more than radius + {MAX_STEM_LENGTH} m",
        )


def _check_unique_names(scene: Scene) -> None:
    seen: dict[str, str] = {}
    groups = (("primitives", scene.primitives), ("fruit", scene.fruit), ("bins", scene.bins))
    for group, items in groups:
        for i, item in enumerate(items):
            path = f"{group}[{i}].name"
            if item.name in seen:
                _fail(path, f"duplicate name {item.name!r} (also {seen[item.name]})")
            seen[item.name] = path


def _check_terrain(t: Heightfield, f: FloorBounds) -> None:
    if not t.resolution > 0:
        _fail("terrain.resolution", f"must be > 0, got {t.resolution!r}")
    if len(t.heights) < 2:
        _fail("terrain.heights", f"needs at least 2 rows, got {len(t.heights)}")
    ncol = len(t.heights[0])
    if ncol < 2:
        _fail("terrain.heights[0]", f"needs at least 2 values, got {ncol}")
    for i, row in enumerate(t.heights):
        if len(row) != ncol:
            _fail(f"terrain.heights[{i}]", f"row has {len(row)} values, expected {ncol} (ragged)")
    nrow = len(t.heights)
    x_end = t.origin[0] + (ncol - 1) * t.resolution
    y_end = t.origin[1] + (nrow - 1) * t.resolution
    if t.origin[0] > f.xmin or t.origin[1] > f.ymin or x_end < f.xmax or y_end < f.ymax:
        _fail(
            "terrain",
            f"covers x [{t.origin[0]!r}, {x_end!r}], y [{t.origin[1]!r}, {y_end!r}], "
            "which does not contain the floor bounds",
        )


def _check_fruit_clearance(
    fruit: tuple[Fruit, ...], primitives: tuple[Primitive, ...], on_terrain: bool
) -> None:
    if not fruit:
        return
    centres = np.array([f.pos for f in fruit], dtype=float)
    radii = np.array([f.radius for f in fruit])
    if not on_terrain:
        depth = radii - centres[:, 2]
        i = int(np.argmax(depth))
        if depth[i] > OVERLAP_TOLERANCE:
            _fail(f"fruit[{i}] {fruit[i].name!r}", f"goes below the floor by {depth[i]:.3f} m")
    for p in primitives:
        depth = radii - signed_distance(centres, p)
        i = int(np.argmax(depth))
        if depth[i] > OVERLAP_TOLERANCE:
            _fail(
                f"fruit[{i}] {fruit[i].name!r}", f"overlaps obstacle {p.name!r} by {depth[i]:.3f} m"
            )
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2) - radii[:, None] - radii[None]
    np.fill_diagonal(gaps, np.inf)
    i, j = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
    if -gaps[i, j] > OVERLAP_TOLERANCE:
        i, j = min(i, j), max(i, j)
        _fail(
            f"fruit[{j}] {fruit[j].name!r}",
            f"overlaps fruit[{i}] {fruit[i].name!r} by {-gaps[i, j]:.3f} m",
        )
