"""`orchard`: rows of apple trees along x with drivable aisles between them.

Each tree is a trunk (cylinder), scaffold branches (capsules) with side shoots, and leaves (thin
boxes). Apples hang under branches on short stems at 0.4-1.6 m; some have a leaf right in front of
them (occluded), and some hang high near the trunk, out of the arm's reach.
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

FRUIT_Z = (0.4, 1.6)
HIGH_Z = (1.2, 1.6)
"""High apples hang near the trunk (deep) at this height: out of the arm's reach from the aisle."""
LEAF_HALF = (0.045, 0.028, 0.002)


@dataclass(frozen=True)
class OrchardParams:
    rows: int = 2
    trees_per_row: int = 4
    fruit_per_tree: int = 2
    row_spacing: float = 3.0
    tree_spacing: float = 1.6
    branches_per_tree: int = 5
    leaves_per_tree: int = 16
    occluded_fraction: float = 0.25
    high_fraction: float = 0.15


@dataclass(frozen=True)
class _Branch:
    start: np.ndarray
    end: np.ndarray
    radius: float


def orchard(seed: int = 0, **params: float | int) -> Scene:
    """An orchard scene; the default (seed 0, default params) is picksim's default scene."""
    p: OrchardParams = make_params(OrchardParams, "orchard", params)
    rng = np.random.default_rng(seed)
    rs = p.row_spacing
    floor = FloorBounds(
        xmin=-2.3,
        xmax=(p.trees_per_row - 1) * p.tree_spacing + 1.5,
        ymin=-rs / 2,
        ymax=(p.rows - 1) * rs + rs / 2,
    )
    start = BasePose(x=-1.5, y=rs / 2 if p.rows > 1 else rs / 2 - 0.6, yaw=0.0)
    layout = Layout(floor, start)
    for row in range(p.rows):
        for col in range(p.trees_per_row):
            base = np.array([col * p.tree_spacing + rng.normal(0, 0.05), row * rs, 0.0])
            _tree(layout, rng, p, base, f"{row}_{col}")
    layout.add_bin(
        Bin(name="bin_0", pos=(start.x, start.y - 1.0, 0.2), half_extents=(0.3, 0.2, 0.2))
    )
    return Scene(
        name=f"orchard-{seed}",
        generator="orchard",
        seed=seed,
        params=params_tuple(p),
        floor=floor,
        base_start=start,
        primitives=tuple(layout.primitives),
        fruit=tuple(layout.fruit),
        bins=tuple(layout.bins),
    )


def _tree(
    layout: Layout, rng: np.random.Generator, p: OrchardParams, base: np.ndarray, tag: str
) -> None:
    height = rng.uniform(1.3, 1.6)
    radius = rng.uniform(0.05, 0.07)
    trunk = Primitive(
        name=f"trunk_{tag}",
        shape="cylinder",
        size=(radius, height / 2),
        pos=vec3(base + [0, 0, height / 2]),
        kind="trunk",
    )
    if not layout.add(trunk):
        return
    branches = _branches(layout, rng, p, base, height, tag)
    if not branches:
        return
    for i in range(p.fruit_per_tree):
        name = f"apple_{tag}_{i}"
        fruit = None
        if rng.random() < p.high_fraction:
            fruit = _hang_apple(layout, rng, branches, name, HIGH_Z, (0.15, 0.45))
        if fruit is None:
            fruit = _hang_apple(layout, rng, branches, name, FRUIT_Z, (0.3, 1.0))
        if fruit is not None and rng.random() < p.occluded_fraction:
            side = 1.0 if fruit.pos[1] >= base[1] else -1.0  # the aisle this apple faces
            toward = direction(math.pi / 2 * side + rng.normal(0, 0.3), rng.normal(0, 0.2))
            centre = np.asarray(fruit.pos) + toward * (fruit.radius + 0.025)
            leaf = _leaf(f"leaf_{tag}_occ{i}", centre, quat_from_z_axis(toward))
            layout.add(leaf)
    for i in range(p.leaves_per_tree):
        branch = branches[rng.integers(len(branches))]
        on_branch = branch.start + rng.uniform(0.3, 1.0) * (branch.end - branch.start)
        offset = rng.normal(size=3)
        offset *= rng.uniform(0.03, 0.07) / np.linalg.norm(offset)
        layout.add(_leaf(f"leaf_{tag}_{i}", on_branch + offset, random_quat(rng)), fruit_gap=0.01)


def _leaf(name: str, centre: np.ndarray, quat: tuple[float, float, float, float]) -> Primitive:
    return Primitive(
        name=name, shape="box", size=LEAF_HALF, pos=vec3(centre), quat=quat, kind="leaf"
    )


def _branches(
    layout: Layout,
    rng: np.random.Generator,
    p: OrchardParams,
    base: np.ndarray,
    height: float,
    tag: str,
) -> list[_Branch]:
    """Scaffold branches up the trunk, each maybe with one side shoot; the ones layout accepted."""
    accepted: list[_Branch] = []
    for k in range(p.branches_per_tree):
        z = 0.55 + (height - 0.65) * (k + rng.uniform(0.2, 0.8)) / p.branches_per_tree
        if k < 2:  # the lowest tier runs along the row and closes the gaps between trees
            azimuth = math.pi * k + rng.normal(0, 0.15)
            length = rng.uniform(0.45, 0.6)
        else:  # the others reach out toward the aisles
            azimuth = math.pi / 2 * (1 if k % 2 == 0 else -1) + rng.normal(0, 0.5)
            length = rng.uniform(0.35, 0.6)
        start = base + [0, 0, z]
        end = start + length * direction(azimuth, rng.uniform(0.1, 0.6))
        scaffold = _Branch(start, end, rng.uniform(0.02, 0.03))
        if not _add_branch(layout, scaffold, f"branch_{tag}_{k}"):
            continue
        accepted.append(scaffold)
        if rng.random() < 0.7:
            fork = start + rng.uniform(0.4, 0.8) * (end - start)
            turn = rng.choice([-1.0, 1.0]) * rng.uniform(0.4, 0.9)
            shoot_dir = direction(azimuth + turn, rng.uniform(-0.1, 0.5))
            shoot = _Branch(fork, fork + rng.uniform(0.15, 0.3) * shoot_dir, 0.012)
            if _add_branch(layout, shoot, f"branch_{tag}_{k}s"):
                accepted.append(shoot)
    return accepted


def _add_branch(layout: Layout, branch: _Branch, name: str) -> bool:
    pos, quat, half_length = segment_pose(branch.start, branch.end)
    capsule = Primitive(
        name=name, shape="capsule", size=(branch.radius, half_length), pos=pos, quat=quat
    )
    return layout.add(capsule)


def _hang_apple(
    layout: Layout,
    rng: np.random.Generator,
    branches: list[_Branch],
    name: str,
    z_range: tuple[float, float],
    t_range: tuple[float, float],
) -> Fruit | None:
    """Hang an apple at height `z_range` under a branch point at fraction `t_range` of its length
    from the trunk; None if 50 tries found no clear spot.
    """
    for _ in range(50):
        branch = branches[rng.integers(len(branches))]
        on_axis = branch.start + rng.uniform(*t_range) * (branch.end - branch.start)
        anchor = on_axis - [0, 0, 0.8 * branch.radius]
        radius = rng.uniform(0.035, 0.045)
        centre = anchor - [0, 0, radius + rng.uniform(0.02, 0.04)]
        if not z_range[0] <= centre[2] <= z_range[1]:
            continue
        fruit = Fruit(
            name=name,
            pos=vec3(centre),
            radius=float(radius),
            stem_anchor=vec3(anchor),
            detach_force_n=float(rng.uniform(5.0, 20.0)),
            mass_kg=float(rng.uniform(0.1, 0.2)),
        )
        if layout.add_fruit(fruit):
            return fruit
    return None
