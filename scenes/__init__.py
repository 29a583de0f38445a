"""The world as plain data: scene model, JSON in/out with validation, geometry, generators.

`scenes` imports neither robots, planner nor sim; `scenes.mujoco_bodies` (not re-exported here, so
that importing `scenes` does not need MuJoCo) turns a Scene into MuJoCo bodies.
"""

from picksim.scenes.generators import DEFAULT_SCENE, GENERATORS, generate
from picksim.scenes.geometry import aabb, quat_to_matrix, signed_distance
from picksim.scenes.io import (
    dumps_scene,
    load_scene,
    loads_scene,
    save_scene,
    scene_from_dict,
    scene_to_dict,
)
from picksim.scenes.model import (
    KINDS,
    SHAPES,
    BasePose,
    Bin,
    FloorBounds,
    Fruit,
    Heightfield,
    Primitive,
    Scene,
)
from picksim.scenes.validate import SCHEMA_VERSION, SceneError, validate_scene

__all__ = [
    "DEFAULT_SCENE",
    "GENERATORS",
    "KINDS",
    "SCHEMA_VERSION",
    "SHAPES",
    "BasePose",
    "Bin",
    "FloorBounds",
    "Fruit",
    "Heightfield",
    "Primitive",
    "Scene",
    "SceneError",
    "aabb",
    "dumps_scene",
    "generate",
    "load_scene",
    "loads_scene",
    "quat_to_matrix",
    "save_scene",
    "scene_from_dict",
    "scene_to_dict",
    "signed_distance",
    "validate_scene",
]
