"""Stems that give way: a fruit's stem weld is released once the force it carries exceeds the
fruit's detachment force (read from MuJoCo's constraint force, not assumed)."""

from __future__ import annotations

import mujoco

from picksim.scenes.model import Fruit
from picksim.sim.episode.equality import weld_force
from picksim.sim.world import World


class StemMonitor:
    """Watches the stem of one fruit at a time (the one being pulled)."""

    def __init__(self, world: World) -> None:
        self.world = world
        self.fruit: Fruit | None = None
        self.eq_id = -1
        self.peak_force_n = 0.0
        self.detached_at: float | None = None

    def watch(self, fruit: Fruit | None) -> None:
        self.fruit = fruit
        self.eq_id = self.world.model.equality(f"stem/{fruit.name}").id if fruit else -1
        self.peak_force_n = 0.0
        self.detached_at = None

    def update(self, data: mujoco.MjData) -> None:
        if self.fruit is None or not data.eq_active[self.eq_id]:
            return
        force = weld_force(self.world.model, data, self.eq_id)
        self.peak_force_n = max(self.peak_force_n, force)
        if force > self.fruit.detach_force_n:
            data.eq_active[self.eq_id] = 0
            self.detached_at = float(data.time)
