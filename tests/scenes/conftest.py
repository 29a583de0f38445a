"""Shared fixtures for the scenes tests: generated scenes are cached for the whole session."""

from __future__ import annotations

import functools
from collections.abc import Callable

import pytest

from picksim.scenes import GENERATORS, Scene, generate

SEEDS = (0, 1, 2)
CASES = [(name, seed) for name in GENERATORS for seed in SEEDS]
PICKING = ("orchard", "trellis", "shelf")


@functools.cache
def _cached(name: str, seed: int) -> Scene:
    return generate(name, seed)


@pytest.fixture(scope="session")
def scene_of() -> Callable[[str, int], Scene]:
    """`scene_of(name, seed)`: the generated scene with default params, built once per session."""
    return _cached
