"""Malformed scene files each fail with one line naming the field; good scenes pass untouched."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from conftest import CASES

from picksim.scenes.io import dumps_scene, load_scene, scene_from_dict
from picksim.scenes.validate import SceneError, validate_scene


def valid() -> dict[str, Any]:
    """A small hand-made scene: a branch with an apple hanging under it, a leaf, a bin."""
    return {
        "schema_version": 1,
        "name": "tiny",
        "generator": "hand",
        "seed": 0,
        "params": {"rows": 1},
        "floor": {"xmin": -2.0, "xmax": 2.0, "ymin": -2.0, "ymax": 2.0},
        "base_start": {"x": -1.5, "y": -1.5, "yaw": 0.0},
        "primitives": [
            {
                "name": "branch_0",
                "shape": "capsule",
                "size": [0.02, 0.3],
                "pos": [0.5, 0.5, 1.0],
                "quat": [math.sqrt(0.5), 0.0, math.sqrt(0.5), 0.0],
                "kind": "branch",
            },
            {
                "name": "leaf_0",
                "shape": "box",
                "size": [0.04, 0.03, 0.002],
                "pos": [0.5, 0.6, 0.9],
                "quat": [1.0, 0.0, 0.0, 0.0],
                "kind": "leaf",
            },
        ],
        "fruit": [
            {
                "name": "apple_0",
                "pos": [0.5, 0.5, 0.9],
                "radius": 0.04,
                "stem_anchor": [0.5, 0.5, 0.98],
                "detach_force_n": 10.0,
                "ripe": True,
                "mass_kg": 0.15,
            }
        ],
        "bins": [{"name": "bin_0", "pos": [1.5, -1.5, 0.2], "half_extents": [0.3, 0.2, 0.2]}],
        "terrain": None,
        "goal": None,
    }


def below_floor() -> dict[str, Any]:
    return dict(valid()["fruit"][0], pos=[-1.0, 1.0, 0.01], stem_anchor=[-1.0, 1.0, 0.08])


def terrain(heights: list[list[float]], resolution: float = 2.0) -> dict[str, Any]:
    return {"origin": [-2.0, -2.0], "resolution": resolution, "heights": heights}


def edit(change: Callable[[dict[str, Any]], object]) -> str:
    d = copy.deepcopy(valid())
    change(d)
    return json.dumps(d)


def _set(path: str, value: object) -> Callable[[dict[str, Any]], None]:
    """An edit that sets d[...][...] = value along a dotted path with integer list indices."""

    def change(d: dict[str, Any]) -> None:
        *parents, last = [int(k) if k.isdigit() else k for k in path.split(".")]
        for key in parents:
            d = d[key]
        d[last] = value

    return change


NAN_TEXT = json.dumps(valid()).replace('"pos": [0.5, 0.5, 1.0]', '"pos": [0.5, NaN, 1.0]')
INF_TEXT = json.dumps(valid()).replace('"radius": 0.04', '"radius": Infinity')

# (file text, the exact start of the one-line message)
MALFORMED: list[tuple[str, str]] = [
    ('{"name": "x",\n  "seed" 0}', "invalid JSON at line 2, column 10"),
    ("[1, 2, 3]", "top level: must be a JSON object, got a list"),
    (edit(lambda d: d.pop("floor")), "floor: missing field"),
    (edit(lambda d: d["fruit"][0].pop("radius")), "fruit[0].radius: missing field"),
    (edit(_set("primitives.0.colour", "red")), "primitives[0].colour: unknown field"),
    (edit(_set("primitives.0.size.0", True)), "primitives[0].size[0]: must be a number, got true"),
    (edit(_set("fruit.0.radius", "big")), "fruit[0].radius: must be a number, got string 'big'"),
    (edit(_set("seed", 1.5)), "seed: must be an integer, got 1.5"),
    (edit(_set("fruit.0.ripe", "yes")), "fruit[0].ripe: must be true or false"),
    (edit(_set("primitives", {})), "primitives: must be a list, got an object"),
    (edit(_set("params.rows", [1])), "params.rows: must be a number, string or boolean"),
    (NAN_TEXT, "primitives[0].pos[1]: must be finite, got nan"),
    (INF_TEXT, "fruit[0].radius: must be finite, got inf"),
    (edit(_set("primitives.1.size.0", -0.1)), "primitives[1].size[0]: must be > 0, got -0.1"),
    (edit(_set("primitives.0.size.1", 0)), "primitives[0].size[1]: must be > 0, got 0.0"),
    (edit(_set("primitives.0.pos", [1.0, 2.0])), "primitives[0].pos: must have 3 numbers, got 2"),
    (edit(_set("primitives.1.size", [0.1, 0.1])), "primitives[1].size: a box needs 3 numbers"),
    (edit(_set("primitives.0.shape", "cone")), "primitives[0].shape: unknown shape 'cone'"),
    (edit(_set("primitives.1.kind", "tree")), "primitives[1].kind: unknown kind 'tree'"),
    (edit(_set("primitives.1.quat", [2.0, 0, 0, 0])), "primitives[1].quat: not a unit quaternion"),
    (edit(_set("primitives.1.quat", [1.0, 0, 0])), "primitives[1].quat: must have 4 numbers"),
    (
        edit(_set("fruit.0.pos", [0.5, 0.5, 0.98])),
        "fruit[0] 'apple_0': overlaps obstacle 'branch_0' by 0.040 m",
    ),
    (edit(_set("fruit.0.stem_anchor", [0.5, 0.5, 1.2])), "fruit[0].stem_anchor: 0.300 m from"),
    (edit(_set("fruit.0.detach_force_n", -1)), "fruit[0].detach_force_n: must be >= 0, got -1.0"),
    (edit(_set("fruit.0.mass_kg", 0.0)), "fruit[0].mass_kg: must be > 0, got 0.0"),
    (edit(_set("floor.xmin", 3.0)), "floor: xmin (3.0) must be < xmax (2.0)"),
    (edit(_set("base_start.x", 5.0)), "base_start: (5.0, -1.5) is outside the floor bounds"),
    (edit(_set("fruit.0.name", "leaf_0")), "fruit[0].name: duplicate name 'leaf_0' (also prim"),
    (edit(_set("primitives.0.name", "tree/branch")), "primitives[0].name: 'tree/branch' must not"),
    (edit(_set("primitives.1.name", "")), "primitives[1].name: must not be empty"),
    (edit(_set("bins.0.half_extents.2", 0.01)), "bins[0].half_extents[2]: must be >= 0.02"),
    (edit(lambda d: d.update(fruit=[below_floor()])), "fruit[0] 'apple_0': goes below the floor"),
    (
        edit(_set("terrain", terrain([[0.0, 0.0, 0.0], [0.0, 0.0], [0.0, 0.0, 0.0]]))),
        "terrain.heights[1]: row has 2 values, expected 3",
    ),
    (
        edit(_set("terrain", terrain([[0.0, 0.0, 0.0]] * 3, resolution=0.0))),
        "terrain.resolution: must be > 0, got 0.0",
    ),
    (
        edit(_set("terrain", terrain([[0.0, 0.0], [0.0, 0.0]]))),
        "terrain: covers x [-2.0, 0.0], y [-2.0, 0.0], which does not contain the floor",
    ),
    (
        edit(_set("schema_version", 2)),
        "schema_version: unsupported version 2 (this picksim reads 1)",
    ),
    (edit(_set("goal", [1.0, 2.0])), "goal: must have 3 numbers, got 2"),
]


@pytest.mark.parametrize("text, message", MALFORMED, ids=[m.split(":")[0] for _, m in MALFORMED])
def test_malformed_file_raises_one_line_naming_the_field(tmp_path: Path, text: str, message: str):
    path = tmp_path / "scene.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(SceneError) as error:
        load_scene(path)
    assert "\n" not in str(error.value)
    assert str(error.value).startswith(message), str(error.value)


def test_the_hand_made_scene_and_every_variant_base_is_valid() -> None:
    scene = scene_from_dict(valid())
    assert scene.fruit[0].name == "apple_0"
    flat = edit(_set("terrain", terrain([[0.0, 0.0, 0.0]] * 3)))
    assert scene_from_dict(json.loads(flat)).terrain.shape == (3, 3)


def test_a_fruit_may_touch_a_branch_within_the_tolerance() -> None:
    # The capsule's surface is at z = 0.98 below its axis: 1 mm of overlap passes, 3 mm fails.
    scene_from_dict(json.loads(edit(_set("fruit.0.pos", [0.5, 0.5, 0.941]))))
    with pytest.raises(SceneError, match="overlaps obstacle 'branch_0' by 0.003 m"):
        scene_from_dict(json.loads(edit(_set("fruit.0.pos", [0.5, 0.5, 0.943]))))


def test_fruit_overlapping_each_other_are_rejected() -> None:
    def second_apple(d: dict[str, Any]) -> None:
        d["fruit"].append(dict(d["fruit"][0], name="apple_1", pos=[0.5, 0.46, 0.9]))

    with pytest.raises(SceneError, match=r"^fruit\[1\] 'apple_1': overlaps fruit\[0\] 'apple_0'"):
        scene_from_dict(json.loads(edit(second_apple)))


def test_near_unit_quaternions_are_normalised_and_unit_ones_kept_bit_for_bit() -> None:
    near = [1.0 + 5e-7, 0.0, 0.0, 0.0]
    scene = scene_from_dict(json.loads(edit(_set("primitives.1.quat", near))))
    assert scene.primitives[1].quat == (1.0, 0.0, 0.0, 0.0)
    assert scene.primitives[0].quat == tuple(valid()["primitives"][0]["quat"])


def test_validate_scene_checks_scenes_built_in_python() -> None:
    scene = scene_from_dict(valid())
    leaf = dataclasses.replace(scene.primitives[1], size=(0.04, -0.03, 0.002))
    with pytest.raises(SceneError, match=r"^primitives\[1\]\.size\[1\]: must be > 0, got -0.03$"):
        validate_scene(dataclasses.replace(scene, primitives=(scene.primitives[0], leaf)))
    nan_pose = dataclasses.replace(scene.base_start, yaw=math.nan)
    with pytest.raises(SceneError, match=r"^base_start\.yaw: must be finite, got nan$"):
        validate_scene(dataclasses.replace(scene, base_start=nan_pose))


@pytest.mark.parametrize("name, seed", CASES)
def test_generated_scenes_are_valid_and_unchanged_by_validation(scene_of, name: str, seed: int):
    scene = scene_of(name, seed)
    assert validate_scene(scene) == scene
    assert dumps_scene(scene)  # dumping validates too
