"""`trellis`: greenhouse rows of vertical plant stems tied to support wires, with narrow aisles.

Each row is a line of stems (thin capsules) from the substrate up to a top wire strung between two
posts; tomatoes hang beside the stems at 0.4-1.6 m (a few up to 1.8 m, out of reach) with leaves
around them, some right in front.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from picksim.scenes.generators.common import (
    Layout,
    direction,
    make_params,
    params_tuple,
    random_quat,
    vec3,
)
from picksim.scenes.geometry import quat_from_z_axis, segment_pose
from picksim.scenes.model import BasePose, Bin, FloorBounds, Fruit, Primitive, Scene

STEM_RADIUS = 0.012
WIRE_HEIGHT = 1.9
POST_OFFSET = 0.3
"""Posts stand this far (m) beyond the first and last stem of a row."""
CANOPY_HALF_WIDTH = 0.15
"""How far (m) fruit and leaves reach from a row's centre line: sets the row spacing."""
LEAF_HALF = (0.06, 0.04, 0.002)
FRUIT_Z = (0.4, 1.6)
HIGH_Z = (1.65, 1.8)


@dataclass(frozen=True)
class TrellisParams:
    rows: int = 2
    stems_per_row: int = 8
    stem_spacing: float = 0.4
    fruit_per_row: int = 8
    leaves_per_row: int = 10
    aisle_width: float = 1.1
    occluded_fraction: float = 0.25
    high_fraction: float = 0.15


def trellis(seed: int = 0, **params: float | int) -> Scene:
    """A greenhouse scene with `rows` trellised rows along x and aisles of `aisle_width`."""
    p: TrellisParams = make_params(TrellisParams, "trellis", params)
    rng = np.random.default_rng(seed)
    spacing = p.aisle_width + 2 * CANOPY_HALF_WIDTH
    length = (p.stems_per_row - 1) * p.stem_spacing
    floor = FloorBounds(
        xmin=-2.2,
        xmax=length + POST_OFFSET + 1.2,
        ymin=-spacing / 2,
        ymax=(p.rows - 1) * spacing + spacing / 2,
    )
    start_y = spacing / 2 if p.rows > 1 else 0.0
    start = BasePose(x=-1.4, y=start_y, yaw=0.0)
    layout = Layout(floor, start)
    for row in range(p.rows):
        _row(layout, rng, p, row * spacing, length, str(row))
    layout.add_bin(Bin(name="bin_0", pos=(-1.4, start_y - 1.0, 0.2), half_extents=(0.3, 0.2, 0.2)))
    return Scene(
        name=f"trellis-{seed}",
        generator="trellis",
        seed=seed,
        params=params_tuple(p),
        floor=floor,
        base_start=start,
        primitives=tuple(layout.primitives),
        fruit=tuple(layout.fruit),
        bins=tuple(layout.bins),
    )


def _row(
    layout: Layout, rng: np.random.Generator, p: TrellisParams, y: float, length: float, tag: str
) -> None:
    for end, x in (("a", -POST_OFFSET), ("b", length + POST_OFFSET)):
        post = Primitive(
            name=f"post_{tag}{end}",
            shape="cylinder",
            size=(0.04, 1.05),
            pos=(x, y, 1.05),
            kind="post",
        )
        layout.add(post)
    pos, quat, half = segment_pose(
        np.array([-POST_OFFSET, y, WIRE_HEIGHT]), np.array([length + POST_OFFSET, y, WIRE_HEIGHT])
    )
    layout.add(Primitive(f"wire_{tag}", "capsule", (0.004, half), pos, quat, kind="wire"))
    stems = []
    for j in range(p.stems_per_row):
        bottom = np.array([j * p.stem_spacing, y, 0.05])
        top = np.array([bottom[0] + rng.normal(0, 0.02), y + rng.normal(0, 0.02), WIRE_HEIGHT])
        pos, quat, half = segment_pose(bottom, top)
        if layout.add(
            Primitive(f"stem_{tag}_{j}", "capsule", (STEM_RADIUS, half), pos, quat, "stem")
        ):
            stems.append((bottom, top))
    if not stems:
        return
    for i in range(p.fruit_per_row):
        high = rng.random() < p.high_fraction
        fruit = _hang_tomato(layout, rng, stems, f"tomato_{tag}_{i}", high)
        if fruit is not None and rng.random() < p.occluded_fraction:
            side = 1.0 if fruit.pos[1] >= y else -1.0
            toward = direction(math.pi / 2 * side + rng.normal(0, 0.3), rng.normal(0, 0.2))
            centre = np.asarray(fruit.pos) + toward * (fruit.radius + 0.025)
            layout.add(_leaf(f"leaf_{tag}_occ{i}", centre, quat_from_z_axis(toward)))
    for i in range(p.leaves_per_row):
        bottom, top = stems[rng.integers(len(stems))]
        on_stem = bottom + rng.uniform(0.2, 0.95) * (top - bottom)
        side = rng.choice([-1.0, 1.0])
        centre = on_stem + [rng.normal(0, 0.03), side * rng.uniform(0.05, 0.11), 0.0]
        layout.add(_leaf(f"leaf_{tag}_{i}", centre, random_quat(rng)), fruit_gap=0.01)


def _leaf(name: str, centre: np.ndarray, quat: tuple[float, float, float, float]) -> Primitive:
    return Primitive(
        name=name, shape="box", size=LEAF_HALF, pos=vec3(centre), quat=quat, kind="leaf"
    )


def _hang_tomato(
    layout: Layout,
    rng: np.random.Generator,
    stems: list[tuple[np.ndarray, np.ndarray]],
    name: str,
    high: bool,
) -> Fruit | None:
    """Hang a tomato beside a random stem, on the side of either aisle; None if no clear spot.

    A `high` tomato hangs above the arm's reach from the aisle.
    """
    for _ in range(40):
        bottom, top = stems[rng.integers(len(stems))]
        z = rng.uniform(*(HIGH_Z if high else FRUIT_Z))
        axis = bottom + (z - bottom[2]) / (top[2] - bottom[2]) * (top - bottom)
        radius = rng.uniform(0.03, 0.045)
        side = rng.choice([-1.0, 1.0])
        offset = STEM_RADIUS + radius + rng.uniform(0.01, 0.03)
        centre = axis + [rng.normal(0, 0.02), side * offset, 0.0]
        anchor = centre + [0.0, 0.0, radius + rng.uniform(0.02, 0.04)]
        fruit = Fruit(
            name=name,
            pos=vec3(centre),
            radius=float(radius),
            stem_anchor=vec3(anchor),
            detach_force_n=float(rng.uniform(3.0, 12.0)),
            mass_kg=float(rng.uniform(0.1, 0.18)),
        )
        if layout.add_fruit(fruit):
            return fruit
    return None
