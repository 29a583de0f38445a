"""Turn the user's `--scene` argument (a generator name or a JSON file) into a Scene."""

from __future__ import annotations

from pathlib import Path

from picksim.scenes import generators
from picksim.scenes.io import load_scene
from picksim.scenes.model import Scene
from picksim.sim.errors import InputError

DEFAULT_SCENE = "orchard"
DEFAULT_SEED = 0


def resolve_scene(arg: str, seed: int) -> Scene:
    """A generated scene by name, or a scene file (validated; errors name the field)."""
    if arg in generators.GENERATORS:
        return generators.generate(arg, seed)
    path = Path(arg)
    if path.suffix == ".json" or path.exists():
        if not path.is_file():
            raise InputError(f"scene file not found: {path}")
        return load_scene(path)
    names = ", ".join(sorted(generators.GENERATORS))
    raise InputError(f"unknown scene {arg!r}: give a generator ({names}) or a .json file")
