"""Moving fruit: a driven stem. Each hanging fruit's stem anchor is moved sinusoidally in the
horizontal plane (amplitude A, a per-fruit direction, frequency and phase drawn from the episode
seed), so the fruit sways as if its branch were compliant. The weld carries the fruit along;
detaching the stem stops the motion for that fruit."""

from __future__ import annotations

import mujoco
import numpy as np

from picksim.sim.world import SLEEP, World

FREQUENCY_RANGE_HZ = (0.3, 0.6)


class SwayDriver:
    def __init__(self, world: World, amplitude_m: float, rng: np.random.Generator) -> None:
        model = world.model
        self.amplitude = float(amplitude_m)
        fruit = world.scene.fruit
        self.eq_ids = np.array([model.equality(f"stem/{f.name}").id for f in fruit], dtype=int)
        self.anchor0 = model.eq_data[self.eq_ids, 0:3].copy() if len(fruit) else np.zeros((0, 3))
        heading = rng.uniform(0, 2 * np.pi, len(fruit))
        self.direction = np.column_stack([np.cos(heading), np.sin(heading), np.zeros(len(fruit))])
        self.omega = 2 * np.pi * rng.uniform(*FREQUENCY_RANGE_HZ, len(fruit))
        self.phase = rng.uniform(0, 2 * np.pi, len(fruit))
        self.model = model
        if self.active:  # a moved anchor does not wake its fruit: nothing sleeps while it sways
            model.opt.enableflags &= ~SLEEP

    @property
    def active(self) -> bool:
        return self.amplitude > 0 and len(self.eq_ids) > 0

    def offset(self, t: float) -> np.ndarray:
        """(n_fruit, 3) anchor displacement at time t (zero at t = 0: fruit start at rest)."""
        s = np.sin(self.omega * t + self.phase) - np.sin(self.phase)
        return self.amplitude * s[:, None] * self.direction

    def envelope(self, k: int, t: float, pos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Fruit k's sway envelope, the fruit at `pos` at time t: the middle of the line its
        centre sweeps, and half that line as a vector (the anchor's swing, which the weld
        carries the fruit along)."""
        along = self.amplitude * self.direction[k]
        swing = np.sin(self.omega[k] * t + self.phase[k])
        return np.asarray(pos, dtype=float) - swing * along, along

    def ahead(self, k: int, t: float, pos: np.ndarray, later_s: np.ndarray) -> np.ndarray:
        """(len(later_s), 3) where fruit k, at `pos` at time t, will be `later_s` seconds on if
        it follows its anchor (what a tracker that fitted the sway would predict; a fruit that
        knocks into a neighbour or a leaf leaves the sinusoid)."""
        mid, along = self.envelope(k, t, pos)
        swing = np.sin(self.omega[k] * (t + np.asarray(later_s, dtype=float)) + self.phase[k])
        return mid + swing[:, None] * along

    def update(self, data: mujoco.MjData) -> None:
        if self.active:
            self.model.eq_data[self.eq_ids, 0:3] = self.anchor0 + self.offset(data.time)
