"""A Scene as MuJoCo bodies in an `MjSpec`: static obstacle geoms, free fruit held by welds, bins.

Names (stable, used by sim and metrics):
- each primitive: a worldbody geom named exactly `primitive.name`;
- the floor: geom `scene/floor` (a plane), or `scene/terrain` (an hfield of the same name);
- each fruit: body, free joint and sphere geom all named `fruit/<name>`, held by an ACTIVE weld
  equality `stem/<name>` (name1 = the fruit body, name2 = world) anchored at the stem anchor,
  which sim deactivates to detach the fruit;
- each bin: five geoms `bin/<name>/bottom`, `bin/<name>/wall_x-`, ... forming an open box.
Geoms keep MuJoCo's default contype/conaffinity (1/1).
"""

from __future__ import annotations

import mujoco
import numpy as np

from picksim.scenes.model import Bin, Fruit, Heightfield, Primitive, Scene

KIND_RGBA: dict[str, tuple[float, float, float, float]] = {
    "ground": (0.45, 0.42, 0.36, 1.0),
    "trunk": (0.42, 0.29, 0.17, 1.0),
    "branch": (0.52, 0.37, 0.22, 1.0),
    "leaf": (0.25, 0.60, 0.22, 1.0),
    "stem": (0.35, 0.55, 0.25, 1.0),
    "post": (0.55, 0.55, 0.58, 1.0),
    "wire": (0.75, 0.75, 0.78, 1.0),
    "wall": (0.80, 0.78, 0.72, 1.0),
    "shelf": (0.70, 0.58, 0.40, 1.0),
    "building": (0.62, 0.63, 0.68, 1.0),
    "rock": (0.50, 0.48, 0.46, 1.0),
}
FRUIT_RGBA = (0.85, 0.12, 0.10, 1.0)
UNRIPE_RGBA = (0.45, 0.70, 0.20, 1.0)
FLOOR_RGBA = (0.40, 0.45, 0.35, 1.0)
BIN_RGBA = (0.20, 0.35, 0.70, 1.0)
FRUIT_TORSIONAL_FRICTION = 0.01
FRUIT_ROLLING_FRICTION = 0.005
BIN_WALL = 0.005
"""Half thickness (m) of a bin's walls and bottom."""
TERRAIN_BASE = 0.5
"""Depth (m) of the solid block MuJoCo puts under a heightfield."""

_GEOM_TYPE = {
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
}


def add_scene_to_spec(spec: mujoco.MjSpec, scene: Scene) -> None:
    """Add the scene's floor or terrain, obstacles, fruit (with stem welds) and bins to `spec`."""
    if scene.terrain is None:
        _add_floor(spec, scene)
    else:
        _add_terrain(spec, scene.terrain)
    for primitive in scene.primitives:
        _add_primitive(spec, primitive)
    for fruit in scene.fruit:
        _add_fruit(spec, fruit)
    for b in scene.bins:
        _add_bin(spec, b)


def _padded(size: tuple[float, ...]) -> list[float]:
    return [*size, *([0.0] * (3 - len(size)))]


def _add_floor(spec: mujoco.MjSpec, scene: Scene) -> None:
    f = scene.floor
    spec.worldbody.add_geom(
        name="scene/floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        # A plane collides everywhere; its size only sets how much of it is drawn.
        size=[(f.xmax - f.xmin) / 2 + 1.0, (f.ymax - f.ymin) / 2 + 1.0, 0.1],
        pos=[(f.xmin + f.xmax) / 2, (f.ymin + f.ymax) / 2, 0.0],
        rgba=FLOOR_RGBA,
    )


def _add_terrain(spec: mujoco.MjSpec, terrain: Heightfield) -> None:
    heights = np.asarray(terrain.heights, dtype=float)
    nrow, ncol = heights.shape
    low, high = float(heights.min()), float(heights.max())
    span = high - low
    # MuJoCo normalises elevations to [0, 1] and scales them by size[2]; its row 0 is the lowest
    # y, as in Heightfield. A flat terrain still needs a positive elevation scale.
    elevation = (heights - low) / span if span > 0 else np.zeros_like(heights)
    radius_x = (ncol - 1) * terrain.resolution / 2
    radius_y = (nrow - 1) * terrain.resolution / 2
    spec.add_hfield(
        name="scene/terrain",
        nrow=nrow,
        ncol=ncol,
        size=[radius_x, radius_y, span if span > 0 else 1e-3, TERRAIN_BASE],
        userdata=elevation.ravel().tolist(),
    )
    spec.worldbody.add_geom(
        name="scene/terrain",
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname="scene/terrain",
        pos=[terrain.origin[0] + radius_x, terrain.origin[1] + radius_y, low],
        rgba=KIND_RGBA["ground"],
    )


def _add_primitive(spec: mujoco.MjSpec, p: Primitive) -> None:
    spec.worldbody.add_geom(
        name=p.name,
        type=_GEOM_TYPE[p.shape],
        size=_padded(p.size),
        pos=list(p.pos),
        quat=list(p.quat),
        rgba=KIND_RGBA[p.kind],
    )


def _add_fruit(spec: mujoco.MjSpec, fruit: Fruit) -> None:
    name = f"fruit/{fruit.name}"
    body = spec.worldbody.add_body(name=name, pos=list(fruit.pos))
    body.add_freejoint(name=name)
    body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[fruit.radius, 0.0, 0.0],
        mass=fruit.mass_kg,
        rgba=FRUIT_RGBA if fruit.ripe else UNRIPE_RGBA,
        # Rolling and torsional friction (condim 6): a dropped fruit comes to rest instead of
        # rolling across the floor for ever.
        condim=6,
        friction=[1.0, FRUIT_TORSIONAL_FRICTION, FRUIT_ROLLING_FRICTION],
    )
    anchor = np.asarray(fruit.stem_anchor, dtype=float)
    # Weld data (mjNEQDATA = 12), set in full because MjSpec's default is not a zero anchor:
    # [0:3] anchor in body2's frame (world), [3:6] the same point in body1's frame (the fruit,
    # unrotated), [6:10] orientation of body2 relative to body1 (identity), [10] torquescale,
    # [11] = 0: this relative pose is explicit, mj_setConst must not recompute it.
    data = np.zeros(mujoco.mjNEQDATA)
    data[0:3] = anchor
    data[3:6] = anchor - np.asarray(fruit.pos, dtype=float)
    data[6:10] = (1.0, 0.0, 0.0, 0.0)
    data[10] = 1.0
    spec.add_equality(
        name=f"stem/{fruit.name}",
        type=mujoco.mjtEq.mjEQ_WELD,
        objtype=mujoco.mjtObj.mjOBJ_BODY,
        name1=name,
        name2="world",
        active=True,
        data=data.tolist(),
    )


def _add_bin(spec: mujoco.MjSpec, b: Bin) -> None:
    """An open-top box: a bottom plate and four walls, inside the bin's half extents."""
    x, y, z = b.pos
    hx, hy, hz = b.half_extents
    t = BIN_WALL
    parts = {
        "bottom": ((hx, hy, t), (x, y, z - hz + t)),
        "wall_x-": ((t, hy, hz), (x - hx + t, y, z)),
        "wall_x+": ((t, hy, hz), (x + hx - t, y, z)),
        "wall_y-": ((hx - 2 * t, t, hz), (x, y - hy + t, z)),
        "wall_y+": ((hx - 2 * t, t, hz), (x, y + hy - t, z)),
    }
    for part, (half, pos) in parts.items():
        spec.worldbody.add_geom(
            name=f"bin/{b.name}/{part}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(half),
            pos=list(pos),
            rgba=BIN_RGBA,
        )
