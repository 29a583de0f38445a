"""JSON in and out: byte-identical by seed, exact round trips, atomic writes, strict reading."""

from __future__ import annotations

import dataclasses
import json
import os

import pytest
from conftest import CASES

from picksim.scenes import GENERATORS, Scene, generate
from picksim.scenes.io import (
    dumps_scene,
    load_scene,
    loads_scene,
    save_scene,
    scene_from_dict,
    scene_to_dict,
)
from picksim.scenes.validate import SceneError


@pytest.mark.parametrize("name", sorted(GENERATORS))
def test_same_seed_gives_byte_identical_json_and_another_seed_another_scene(name: str) -> None:
    first = dumps_scene(generate(name, 7))
    again = dumps_scene(generate(name, 7))
    assert first.encode() == again.encode()
    assert dumps_scene(generate(name, 8)) != first


@pytest.mark.parametrize("name, seed", CASES)
def test_exact_round_trip_through_a_file(scene_of, tmp_path, name: str, seed: int) -> None:
    scene = scene_of(name, seed)
    path = tmp_path / "scene.json"
    save_scene(scene, path)
    loaded = load_scene(path)
    assert loaded == scene
    assert dumps_scene(loaded) == path.read_text(encoding="utf-8")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # not mkstemp's private 0o600


def test_json_layout_is_plain_and_complete(scene_of) -> None:
    scene = scene_of("orchard", 0)
    data = json.loads(dumps_scene(scene))
    assert set(data) == {f.name for f in dataclasses.fields(Scene)}
    assert data["params"] == dict(scene.params)
    assert data["primitives"][0] == {
        "name": scene.primitives[0].name,
        "shape": scene.primitives[0].shape,
        "size": list(scene.primitives[0].size),
        "pos": list(scene.primitives[0].pos),
        "quat": list(scene.primitives[0].quat),
        "kind": scene.primitives[0].kind,
    }
    assert scene_to_dict(scene) == data
    assert scene_from_dict(data) == scene


def test_ints_are_read_as_floats_and_defaults_may_be_omitted(scene_of) -> None:
    data = json.loads(dumps_scene(scene_of("shelf", 0)))
    data["floor"]["xmin"] = -3
    del data["primitives"][0]["quat"]
    del data["fruit"][0]["ripe"]
    scene = scene_from_dict(data)
    assert scene.floor.xmin == -3.0 and isinstance(scene.floor.xmin, float)
    assert scene.primitives[0].quat == (1.0, 0.0, 0.0, 0.0)
    assert scene.fruit[0].ripe is True


def test_schema_version_may_not_be_omitted(scene_of) -> None:
    data = json.loads(dumps_scene(scene_of("urban", 0)))
    del data["schema_version"]
    with pytest.raises(SceneError, match=r"^schema_version: missing field$"):
        scene_from_dict(data)


def test_a_failed_save_leaves_the_old_file_and_no_temporary(
    scene_of, tmp_path, monkeypatch
) -> None:
    path = tmp_path / "scene.json"
    save_scene(scene_of("urban", 0), path)
    before = path.read_bytes()

    def broken_replace(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", broken_replace)
    with pytest.raises(OSError, match="disk full"):
        save_scene(scene_of("urban", 1), path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["scene.json"]


def test_an_invalid_scene_is_not_saved(scene_of, tmp_path) -> None:
    scene = scene_of("shelf", 0)
    fruit = dataclasses.replace(scene.fruit[0], radius=-0.04)
    bad = dataclasses.replace(scene, fruit=(fruit, *scene.fruit[1:]))
    with pytest.raises(SceneError, match=r"^fruit\[0\]\.radius: must be > 0"):
        save_scene(bad, tmp_path / "bad.json")
    assert list(tmp_path.iterdir()) == []


def test_unreadable_files_are_one_line_scene_errors(tmp_path) -> None:
    with pytest.raises(SceneError, match="cannot read scene file") as missing:
        load_scene(tmp_path / "nope.json")
    (tmp_path / "latin1.json").write_bytes(b'{"name": "caf\xe9"}')
    with pytest.raises(SceneError, match="not UTF-8") as binary:
        load_scene(tmp_path / "latin1.json")
    assert "\n" not in str(missing.value) + str(binary.value)


def test_loads_scene_reports_the_json_position() -> None:
    with pytest.raises(SceneError, match=r"^invalid JSON at line 2, column 7: Expecting ':'"):
        loads_scene('{\n  "a" 1}')
