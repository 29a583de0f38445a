"""What became of one fruit in an episode: its record (a row of metrics.json's `fruit`), and
where it is relative to the robot's bin as MuJoCo has it now (the judge of a pick: the fruit's
body inside the bin's volume; and the pile that the next drop aims at)."""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import mujoco
import numpy as np

from picksim.planner.pick.drop import BinFruit
from picksim.robots import parts
from picksim.sim.world import World


@dataclass
class FruitOutcome:
    name: str
    picked: bool = False
    reachable: bool = False
    attempted: bool = False
    not_attempted: bool = False
    """Never tried because the robot could not move (not a verdict on reachability)."""
    stage: str = ""
    reason: str = ""
    contacts: int = 0
    max_penetration_m: float = 0.0
    touched: list[str] = field(default_factory=list)
    replans: int = 0
    tries: int = 1
    """2 when the first try failed before the cup held the fruit (no stance, the base or the
    arm could not get there, the approach ended off it) and the fruit was tried again after
    all the others."""
    peak_stem_force_n: float = 0.0
    detach_force_n: float = 0.0
    cycle_time_s: float = 0.0
    arm_time_s: float = 0.0
    joint_path_rad: float = 0.0
    tcp_path_m: float = 0.0

    def add_contacts_of(self, earlier: FruitOutcome) -> None:
        """Count an earlier try's robot contacts in this outcome too: the row of a fruit tried
        twice covers both tries (orchard 10704 at sway 0.04: 262 steps in contact in the first
        try were in the episode's total and in no fruit's row)."""
        self.add_contacts(earlier.contacts, earlier.max_penetration_m, earlier.touched)

    def add_contacts(self, steps: int, max_penetration_m: float, touched: Iterable[str]) -> None:
        """Count `steps` more physics steps in contact, as deep and with what they touched."""
        self.contacts += steps
        self.max_penetration_m = max(self.max_penetration_m, max_penetration_m)
        self.touched = sorted(set(self.touched) | set(touched))


BIN_TOLERANCE_M = 1e-3
"""A fruit's centre this far outside the bin's inner box still counts as inside."""


def in_base_frame(world: World, data: mujoco.MjData, name: str) -> np.ndarray:
    """Where fruit `name` is, in the `mobile_base` frame."""
    body = world.model.body(f"fruit/{name}").id
    base = world.model.body("mobile_base").id
    rot = data.xmat[base].reshape(3, 3)
    return rot.T @ (data.xpos[body] - data.xpos[base])


def in_bin(world: World, data: mujoco.MjData, name: str) -> bool:
    """Whether fruit `name`'s centre lies inside the bin's inner box."""
    center, half = parts.bin_inner_box()
    local = in_base_frame(world, data, name)
    return bool(np.all(np.abs(local - np.array(center)) <= np.array(half) + BIN_TOLERANCE_M))


def bin_contents(world: World, data: mujoco.MjData, names: Iterable[str]) -> list[BinFruit]:
    """The fruit `names` (those in the bin) where they lie now, as a camera over it would see."""
    radius = {f.name: f.radius for f in world.scene.fruit}
    return [
        BinFruit(tuple(in_base_frame(world, data, n).tolist()), radius[n]) for n in sorted(names)
    ]
