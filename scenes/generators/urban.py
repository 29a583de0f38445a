"""`urban`: box buildings on square blocks separated by streets, for 3D grid studies.

The start is the street crossing at one corner, the goal the crossing at the far corner; streets
stay free, so both are on open ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from picksim.scenes.generators.common import Layout, make_params, params_tuple
from picksim.scenes.model import BasePose, FloorBounds, Primitive, Scene


@dataclass(frozen=True)
class UrbanParams:
    blocks: int = 3
    block_size: float = 4.5
    street_width: float = 2.0
    lots_per_side: int = 2
    building_fraction: float = 0.8
    min_height: float = 3.0
    max_height: float = 12.0


def urban(seed: int = 0, **params: float | int) -> Scene:
    """A `blocks` x `blocks` city grid; each block split into lots, most with a building."""
    p: UrbanParams = make_params(UrbanParams, "urban", params)
    rng = np.random.default_rng(seed)
    extent = p.blocks * p.block_size + (p.blocks + 1) * p.street_width
    floor = FloorBounds(xmin=0.0, xmax=extent, ymin=0.0, ymax=extent)
    corner = p.street_width / 2
    start = BasePose(x=corner, y=corner, yaw=math.pi / 4)
    layout = Layout(floor, start)
    lot = p.block_size / p.lots_per_side
    for bi in range(p.blocks):
        for bj in range(p.blocks):
            x0 = p.street_width + bi * (p.block_size + p.street_width)
            y0 = p.street_width + bj * (p.block_size + p.street_width)
            for li in range(p.lots_per_side):
                for lj in range(p.lots_per_side):
                    if rng.random() >= p.building_fraction:
                        continue
                    half = rng.uniform(0.3, 0.45, size=2) * lot
                    slack = lot / 2 - half
                    cx = x0 + (li + 0.5) * lot + rng.uniform(-1.0, 1.0) * slack[0]
                    cy = y0 + (lj + 0.5) * lot + rng.uniform(-1.0, 1.0) * slack[1]
                    height = rng.uniform(p.min_height, p.max_height)
                    building = Primitive(
                        name=f"building_{bi}_{bj}_{li}_{lj}",
                        shape="box",
                        size=(float(half[0]), float(half[1]), float(height / 2)),
                        pos=(float(cx), float(cy), float(height / 2)),
                        kind="building",
                    )
                    layout.add(building)
    return Scene(
        name=f"urban-{seed}",
        generator="urban",
        seed=seed,
        params=params_tuple(p),
        floor=floor,
        base_start=start,
        primitives=tuple(layout.primitives),
        goal=(extent - corner, extent - corner, 0.0),
    )
