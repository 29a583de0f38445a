"""The picking episode's view of the fruit: which are obstacles now and where MuJoCo has
them (a swaying one as the line its sway sweeps), where a swaying fruit's stance is planned,
and how the suction weld holds the fruit in the cup. A mixin of `PickEpisode` (it uses the
episode's world, data and sway driver); split out of pick_episode.py by job, unchanged."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator

import numpy as np

from picksim.planner.pick.pick_planner import Payload, SwayingFruit
from picksim.scenes.model import Fruit


class FruitView:
    """The fruit side of `PickEpisode` (see the module docstring)."""

    def others(self) -> list[Fruit]:
        """Every fruit that is an obstacle now, where MuJoCo has it now (hanging, or fallen
        after a failed pick); not the fruit in the bin or in the cup. A fruit swaying on its
        stem is the line its sway sweeps (`SwayingFruit`), not where it is this instant."""
        out: list[Fruit] = []
        for k, f, pos, swaying in self._loose_fruit():
            if swaying:
                mid, half = self.sway.envelope(k, float(self.data.time), pos)
                out.append(SwayingFruit(**{**vars(f), "pos": _vec(mid), "sway": _vec(half)}))
            else:
                out.append(dataclasses.replace(f, pos=_vec(pos)))
        return out

    def _at_sway_middle(self, fruit: Fruit) -> Fruit:
        """The fruit as its stance is planned: a fruit swaying on its stem at the middle of
        the line its sway sweeps (`SwayDriver.envelope`), else as the scene has it. A swaying
        fruit starts anywhere on that line, and can swing up to twice the amplitude from
        where it started: orchard 22702 at sway 0.08, apple_1_3_0's stance was planned for
        where it hung at the start, with the cup's pre-grasp (STANDOFF_M = 10 cm out) in the
        line of its sway, which came 8.2 cm towards the cup from there and met it."""
        for k, f, pos, swaying in self._loose_fruit():
            if f.name == fruit.name and swaying:
                mid, _ = self.sway.envelope(k, float(self.data.time), pos)
                return dataclasses.replace(fruit, pos=_vec(mid))
        return fruit

    def _loose_fruit(self) -> Iterator[tuple[int, Fruit, np.ndarray, bool]]:
        """Every fruit neither in the bin nor in the cup: its index, itself, where MuJoCo has
        it now, and whether it sways on its stem (`others`, and the retreat's `_sway_gap`)."""
        for k, f in enumerate(self.world.scene.fruit):
            if f.name in self.in_bin or f.name == self.held:
                continue
            pos = self.data.xpos[self.world.model.body(f"fruit/{f.name}").id]
            yield k, f, pos, bool(self.sway.active and self.data.eq_active[self.sway.eq_ids[k]])

    def _payload(self, fruit: Fruit) -> Payload:
        """The fruit in the cup as the suction weld holds it (centre in the tool frame)."""
        eq = self.world.model.equality(f"suction/{fruit.name}").id
        center = self.world.model.eq_data[eq, 3:6]
        return Payload(tuple(float(x) for x in center), fruit.radius)


def _vec(x: np.ndarray) -> tuple[float, float, float]:
    return (float(x[0]), float(x[1]), float(x[2]))
