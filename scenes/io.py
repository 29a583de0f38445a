"""Scenes to and from JSON: exact round trips, stable bytes, atomic writes, strict typed reading.

The file is the dataclasses of `scenes.model` written field by field (vectors as lists, params as
an object). Floats are written by repr, so `load_scene(save_scene(s)) == s` bit for bit, and keys
are sorted, so one seed gives one byte string. Reading checks every field's type and then every
value (`scenes.validate`), failing with one line that names the field path.
"""

from __future__ import annotations

import dataclasses
import json
import os
import tempfile
from pathlib import Path
from typing import Any

from picksim.scenes.model import (
    BasePose,
    Bin,
    FloorBounds,
    Fruit,
    Heightfield,
    Primitive,
    Scene,
)
from picksim.scenes.validate import SceneError, check_schema_version, validate_scene

JsonDict = dict[str, Any]


def scene_to_dict(scene: Scene) -> JsonDict:
    """The scene as plain JSON-ready data (dicts, lists, numbers, strings)."""
    out = _plain(scene)
    out["params"] = dict(scene.params)
    return out


def scene_from_dict(data: object) -> Scene:
    """Read and validate a scene from JSON data; raises SceneError naming the bad field."""
    if isinstance(data, dict) and "schema_version" in data:
        check_schema_version(_integer(data["schema_version"], "schema_version"))
    fields = _fields(data, "", Scene, required_extra=("schema_version",))
    kwargs: JsonDict = {}
    for key, value in fields.items():
        kwargs[key] = _READERS[key](value, key)
    return validate_scene(Scene(**kwargs))


def dumps_scene(scene: Scene) -> str:
    """The validated scene's JSON text: sorted keys, floats by repr, one trailing newline."""
    return (
        json.dumps(scene_to_dict(validate_scene(scene)), sort_keys=True, indent=1, allow_nan=False)
        + "\n"
    )


def loads_scene(text: str) -> Scene:
    """Parse and validate scene JSON text."""
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise SceneError(f"invalid JSON at line {e.lineno}, column {e.colno}: {e.msg}") from None
    return scene_from_dict(data)


def save_scene(scene: Scene, path: str | os.PathLike[str]) -> None:
    """Write the scene's JSON atomically: the file is either complete or untouched."""
    text = dumps_scene(scene)
    target = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes the file private; scenes are not
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, target)
    except BaseException:
        os.unlink(tmp)
        raise


def load_scene(path: str | os.PathLike[str]) -> Scene:
    """Read and validate a scene file; any problem is a one-line SceneError."""
    try:
        text = Path(path).read_text(encoding="utf-8")
    except OSError as e:
        raise SceneError(f"{os.fspath(path)}: cannot read scene file: {e.strerror}") from None
    except UnicodeDecodeError as e:
        raise SceneError(f"{os.fspath(path)}: not UTF-8 text ({e.reason})") from None
    return loads_scene(text)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _plain(value: object) -> Any:
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


# --- typed reading: each reader takes (json value, field path) and returns the model value ---


def _describe(value: object) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool | int | float):
        return json.dumps(value, allow_nan=True)
    if isinstance(value, str):
        return f"string {value[:40]!r}"
    return "a list" if isinstance(value, list) else "an object"


def _wrong(path: str, expected: str, value: object) -> SceneError:
    where = path or "top level"
    return SceneError(f"{where}: must be {expected}, got {_describe(value)}")


def _fields(value: object, path: str, cls: type, required_extra: tuple[str, ...] = ()) -> JsonDict:
    """Check that `value` is an object with exactly the fields of dataclass `cls`."""
    if not isinstance(value, dict):
        raise _wrong(path, "a JSON object", value)
    known = {f.name: f for f in dataclasses.fields(cls)}
    for key in value:
        if key not in known:
            expected = ", ".join(sorted(known))
            raise SceneError(
                f"{path}{'.' if path else ''}{key}: unknown field (expected: {expected})"
            )
    for name, f in known.items():
        optional = not (
            f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING
        )
        if name not in value and (not optional or name in required_extra):
            raise SceneError(f"{path}{'.' if path else ''}{name}: missing field")
    return value


def _sub(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _number(value: object, path: str) -> float:
    # bool is an int subclass in Python, but true is not a number in a scene file.
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _wrong(path, "a number", value)
    return float(value)


def _integer(value: object, path: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _wrong(path, "an integer", value)
    return value


def _string(value: object, path: str) -> str:
    if not isinstance(value, str):
        raise _wrong(path, "a string", value)
    return value


def _boolean(value: object, path: str) -> bool:
    if not isinstance(value, bool):
        raise _wrong(path, "true or false", value)
    return value


def _list(value: object, path: str) -> list[Any]:
    if not isinstance(value, list):
        raise _wrong(path, "a list", value)
    return value


def _numbers(value: object, path: str, length: int | None = None) -> tuple[float, ...]:
    items = _list(value, path)
    if length is not None and len(items) != length:
        raise SceneError(f"{path}: must have {length} numbers, got {len(items)}")
    return tuple(_number(v, f"{path}[{i}]") for i, v in enumerate(items))


def _vec3(value: object, path: str) -> tuple[float, float, float]:
    x, y, z = _numbers(value, path, 3)
    return (x, y, z)


def _quat(value: object, path: str) -> tuple[float, float, float, float]:
    w, x, y, z = _numbers(value, path, 4)
    return (w, x, y, z)


def _dataclass(cls: type, readers: dict[str, Any]) -> Any:
    """A reader for dataclass `cls` given one reader per field."""

    def read(value: object, path: str) -> Any:
        fields = _fields(value, path, cls)
        return cls(**{k: readers[k](v, _sub(path, k)) for k, v in fields.items()})

    return read


def _items(read_item: Any) -> Any:
    """A reader for a JSON list of items, each read by `read_item`."""

    def read(value: object, path: str) -> tuple[Any, ...]:
        return tuple(read_item(v, f"{path}[{i}]") for i, v in enumerate(_list(value, path)))

    return read


def _optional(read_value: Any) -> Any:
    def read(value: object, path: str) -> Any:
        return None if value is None else read_value(value, path)

    return read


def _param_value(value: object, path: str) -> float | int | str | bool:
    if isinstance(value, bool | int | float | str):
        return value
    raise _wrong(path, "a number, string or boolean", value)


def _params(value: object, path: str) -> tuple[tuple[str, float | int | str | bool], ...]:
    if not isinstance(value, dict):
        raise _wrong(path, "a JSON object", value)
    return tuple((k, _param_value(v, f"{path}.{k}")) for k, v in sorted(value.items()))


def _heights(value: object, path: str) -> tuple[tuple[float, ...], ...]:
    return tuple(_numbers(row, f"{path}[{i}]") for i, row in enumerate(_list(value, path)))


def _origin(value: object, path: str) -> tuple[float, float]:
    x, y = _numbers(value, path, 2)
    return (x, y)


_read_primitive = _dataclass(
    Primitive,
    {
        "name": _string,
        "shape": _string,
        "size": _numbers,
        "pos": _vec3,
        "quat": _quat,
        "kind": _string,
    },
)
_read_fruit = _dataclass(
    Fruit,
    {
        "name": _string,
        "pos": _vec3,
        "radius": _number,
        "stem_anchor": _vec3,
        "detach_force_n": _number,
        "ripe": _boolean,
        "mass_kg": _number,
    },
)
_read_bin = _dataclass(Bin, {"name": _string, "pos": _vec3, "half_extents": _vec3})
_read_heightfield = _dataclass(
    Heightfield, {"origin": _origin, "resolution": _number, "heights": _heights}
)
_read_floor = _dataclass(FloorBounds, {k: _number for k in ("xmin", "xmax", "ymin", "ymax")})
_read_base_pose = _dataclass(BasePose, {k: _number for k in ("x", "y", "yaw")})

_READERS: dict[str, Any] = {
    "name": _string,
    "generator": _string,
    "seed": _integer,
    "params": _params,
    "floor": _read_floor,
    "base_start": _read_base_pose,
    "primitives": _items(_read_primitive),
    "fruit": _items(_read_fruit),
    "bins": _items(_read_bin),
    "terrain": _optional(_read_heightfield),
    "goal": _optional(_vec3),
    "schema_version": _integer,
}
