"""Seeded scene generators, looked up by name in one explicit registry.

Each generator takes `(seed, **params)`, draws all its randomness from one
`numpy.random.default_rng(seed)` handed down to its helpers, and records the full parameter set
(defaults included) in `Scene.params`: the same name, seed and params give the same scene bytes.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from picksim.scenes.generators.mountain import mountain
from picksim.scenes.generators.orchard import orchard
from picksim.scenes.generators.shelf import shelf
from picksim.scenes.generators.trellis import trellis
from picksim.scenes.generators.urban import urban
from picksim.scenes.model import Scene
from picksim.scenes.validate import SceneError, validate_scene

Generator = Callable[..., Scene]

GENERATORS: dict[str, Generator] = {
    "orchard": orchard,
    "trellis": trellis,
    "shelf": shelf,
    "mountain": mountain,
    "urban": urban,
}
"""Generator name -> function(seed, **params) -> Scene."""

DEFAULT_SCENE = "orchard"
"""picksim's default scene is `generate(DEFAULT_SCENE, 0)`."""


def generate(name: str, seed: int = 0, **params: float | int | str | bool) -> Scene:
    """Build and validate scene `name` from `seed`; bad names, params or seeds raise SceneError."""
    if name not in GENERATORS:
        raise SceneError(f"unknown scene generator {name!r} (known: {', '.join(GENERATORS)})")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise SceneError(f"{name}: seed must be an integer >= 0, got {seed!r}")
    return validate_scene(GENERATORS[name](int(seed), **params))
