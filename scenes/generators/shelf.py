"""`shelf`: two rows of shelf units facing each other across an aisle, with fruit in the bays.

Each unit has boards, side panels, bay dividers and a back panel (all kind shelf). Fruit sit on
the boards, some at the front and some deep at the back; the stem anchor is just under the fruit
(a light hold: the fruit is lying, not hanging) with a small detach force.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from picksim.scenes.generators.common import Layout, make_params, params_tuple, vec3
from picksim.scenes.model import BasePose, Bin, FloorBounds, Fruit, Primitive, Scene

BOARD_HALF_THICKNESS = 0.01
PANEL_HALF_THICKNESS = 0.01
FIRST_BOARD_Z = 0.1
SIT_GAP = 0.001
"""Fruit rest this far (m) above a board so that nothing touches at t = 0."""


@dataclass(frozen=True)
class ShelfParams:
    rows: int = 2
    units_per_row: int = 2
    levels: int = 4
    bays_per_unit: int = 2
    fruit_per_unit: int = 4
    unit_width: float = 1.0
    depth: float = 0.4
    level_height: float = 0.4
    aisle_width: float = 1.6


def shelf(seed: int = 0, **params: float | int) -> Scene:
    """A shelf scene: `rows` (1 or 2) rows of units along x, fronts facing the aisle at y = 0."""
    p: ShelfParams = make_params(ShelfParams, "shelf", params)
    rng = np.random.default_rng(seed)
    reach = p.aisle_width / 2 + p.depth
    floor = FloorBounds(
        xmin=-2.2, xmax=p.units_per_row * p.unit_width + 1.2, ymin=-reach, ymax=reach
    )
    start = BasePose(x=-1.4, y=0.0, yaw=0.0)
    layout = Layout(floor, start)
    for row in range(min(p.rows, 2)):
        facing = -1.0 if row == 0 else 1.0  # row 0 stands at +y and faces -y
        front = -facing * p.aisle_width / 2
        for unit in range(p.units_per_row):
            _unit(layout, p, unit * p.unit_width, front, facing, f"{row}_{unit}")
        for unit in range(p.units_per_row):
            for i in range(p.fruit_per_unit):
                _place_fruit(
                    layout, rng, p, unit * p.unit_width, front, facing, f"{row}_{unit}_{i}"
                )
    layout.add_bin(Bin(name="bin_0", pos=(-1.4, -0.95, 0.2), half_extents=(0.3, 0.15, 0.2)))
    return Scene(
        name=f"shelf-{seed}",
        generator="shelf",
        seed=seed,
        params=params_tuple(p),
        floor=floor,
        base_start=start,
        primitives=tuple(layout.primitives),
        fruit=tuple(layout.fruit),
        bins=tuple(layout.bins),
    )


def _board_z(p: ShelfParams, level: int) -> float:
    return FIRST_BOARD_Z + level * p.level_height


def _unit(layout: Layout, p: ShelfParams, x0: float, front: float, facing: float, tag: str) -> None:
    """Boards (one per level plus a top), panels at bay edges, and a back panel."""
    y_mid = front - facing * p.depth / 2
    top = _board_z(p, p.levels)
    w, d = p.unit_width, p.depth
    for level in range(p.levels + 1):
        size = (w / 2, d / 2, BOARD_HALF_THICKNESS)
        layout.add(_part(f"board_{tag}_{level}", size, (x0 + w / 2, y_mid, _board_z(p, level))))
    # The last unit of a row also closes the row with its right-hand panel.
    last = x0 + w >= p.units_per_row * p.unit_width - 1e-9
    for bay in range(p.bays_per_unit + (1 if last else 0)):
        x = x0 + bay * w / p.bays_per_unit
        size = (PANEL_HALF_THICKNESS, d / 2, top / 2)
        layout.add(_part(f"panel_{tag}_{bay}", size, (x, y_mid, top / 2)))
    y_back = front - facing * (d - PANEL_HALF_THICKNESS)
    size = (w / 2, PANEL_HALF_THICKNESS, top / 2)
    layout.add(_part(f"back_{tag}", size, (x0 + w / 2, y_back, top / 2)))


def _part(
    name: str, half: tuple[float, float, float], pos: tuple[float, float, float]
) -> Primitive:
    return Primitive(name=name, shape="box", size=half, pos=pos, kind="shelf")


def _place_fruit(
    layout: Layout,
    rng: np.random.Generator,
    p: ShelfParams,
    x0: float,
    front: float,
    facing: float,
    tag: str,
) -> None:
    """Set one fruit on a random board of this unit, in a random bay, at a random depth."""
    bay_width = p.unit_width / p.bays_per_unit
    for _ in range(40):
        radius = rng.uniform(0.035, 0.045)
        margin = PANEL_HALF_THICKNESS + radius + 0.01
        bay = rng.integers(p.bays_per_unit)
        x = x0 + bay * bay_width + rng.uniform(margin, bay_width - margin)
        y = front - facing * rng.uniform(radius + 0.02, p.depth - 2 * PANEL_HALF_THICKNESS - margin)
        z = _board_z(p, int(rng.integers(p.levels))) + BOARD_HALF_THICKNESS + SIT_GAP + radius
        centre = np.array([x, y, z])
        fruit = Fruit(
            name=f"orange_{tag}",
            pos=vec3(centre),
            radius=float(radius),
            stem_anchor=vec3(centre - [0.0, 0.0, radius + 0.003]),
            detach_force_n=float(rng.uniform(1.0, 3.0)),
            mass_kg=float(rng.uniform(0.1, 0.2)),
        )
        if layout.add_fruit(fruit, gap=SIT_GAP / 2):
            return
