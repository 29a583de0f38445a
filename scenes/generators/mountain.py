"""`mountain`: Gaussian hills as a heightfield terrain, for 3D grid path-planning studies.

The start (one corner) and the goal (the far corner) sit on flat ground: the hills are masked to
exactly zero within `flat_radius` of both, and ramp up smoothly over the next `flat_radius`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from picksim.scenes.generators.common import make_params, params_tuple
from picksim.scenes.model import BasePose, FloorBounds, Heightfield, Scene


@dataclass(frozen=True)
class MountainParams:
    size: float = 20.0
    resolution: float = 0.25
    hills: int = 6
    max_height: float = 3.0
    flat_radius: float = 2.0


def mountain(seed: int = 0, **params: float | int) -> Scene:
    """A square terrain of side about `size` metres with `hills` random Gaussian hills."""
    p: MountainParams = make_params(MountainParams, "mountain", params)
    rng = np.random.default_rng(seed)
    n = int(math.floor(p.size / p.resolution + 1e-9)) + 1
    extent = (n - 1) * p.resolution
    coords = np.arange(n) * p.resolution
    x, y = np.meshgrid(coords, coords)  # x varies along a row, y down the rows (Heightfield order)
    start = np.array([1.0, 1.0])
    goal = np.array([extent - 1.0, extent - 1.0])
    heights = np.zeros_like(x)
    for _ in range(p.hills):
        cx, cy = rng.uniform(0.1 * extent, 0.9 * extent, size=2)
        sigma = rng.uniform(0.05, 0.15) * extent
        amplitude = rng.uniform(0.3, 1.0) * p.max_height
        heights += amplitude * np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * sigma**2))
    for corner in (start, goal):
        heights *= _flat_mask(np.hypot(x - corner[0], y - corner[1]), p.flat_radius)
    terrain = Heightfield(
        origin=(0.0, 0.0),
        resolution=float(p.resolution),
        heights=tuple(tuple(float(h) for h in row) for row in heights),
    )
    return Scene(
        name=f"mountain-{seed}",
        generator="mountain",
        seed=seed,
        params=params_tuple(p),
        floor=FloorBounds(xmin=0.0, xmax=extent, ymin=0.0, ymax=extent),
        base_start=BasePose(x=float(start[0]), y=float(start[1]), yaw=math.pi / 4),
        terrain=terrain,
        goal=(float(goal[0]), float(goal[1]), 0.0),
    )


def _flat_mask(distance: np.ndarray, radius: float) -> np.ndarray:
    """0 within `radius`, 1 beyond `2 * radius`, smoothstep between."""
    t = np.clip((distance - radius) / radius, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)
