"""Ground truth for collisions: MuJoCo contacts between the robot and the rest of the world,
and between parts of the robot that may not touch (self-collisions).

Only contacts with the geoms currently allowed (the target fruit while the cup approaches, holds
and carries it) and with the payload (fruit already dropped into the robot's own bin) are
ignored. A fruit in the cup, off its stem, is part of the robot until it is released (`hold`):
its contacts with the world count as the robot's (shelf seed 9303: a held orange dragged 4 cm
into a shelf panel went uncounted). Counts, the deepest penetration and the names of the bodies
touched are kept per pick attempt and for the whole episode.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numba as nb
import numpy as np

from picksim.sim.world import World

RESTING_M = 0.002
"""A geom this close to a fruit when the cup takes it is one the fruit rests on or against."""


@dataclass
class ContactTally:
    steps_in_contact: int = 0
    max_penetration_m: float = 0.0
    touched: set[str] = field(default_factory=set)
    first: tuple[float, str, str] | None = None
    """(time, robot geom, other) of the first contact of the attempt."""

    def merge(self, other: ContactTally) -> None:
        self.steps_in_contact += other.steps_in_contact
        self.max_penetration_m = max(self.max_penetration_m, other.max_penetration_m)
        self.touched |= other.touched


@nb.njit(cache=True)
def robot_hits(g1, g2, dist, robot, carried, ignored, rest, held, out):
    """out[k] = contact k (geoms g1[k], g2[k] at distance dist[k]) is one of the robot's; how
    many are. The robot (and the fruit it holds) against the world, unless allowed, and the
    robot against itself: MuJoCo only generates the self pairs that are not excluded
    (parent/child, the SRDF's disabled pairs), so any that touch are a real self-collision
    (e.g. the upper arm on the pedestal); the held fruit against the cup is no contact of
    either kind, nor, until `leave_rest`, against what it rested on. Compiled: it runs every
    physics step (a dozen numpy calls on a few contacts cost ~45 us a step)."""
    n = 0
    for k in range(len(dist)):
        a, b = g1[k], g2[k]
        other = b if carried[a] else a
        rested = (a == held or b == held) and rest[other]
        world = carried[a] != carried[b] and not ignored[other] and not rested
        out[k] = dist[k] <= 0 and (world or (robot[a] and robot[b]))
        n += out[k]
    return n


class ContactMonitor:
    def __init__(self, world: World) -> None:
        self.world = world
        self.allowed_geoms: set[int] = set()
        self.payload_geoms: set[int] = set()
        model = world.model
        bodies = np.fromiter(world.robot_body_ids, dtype=int)
        self._robot_geom = np.isin(model.geom_bodyid, bodies)
        self._ignored = np.zeros(model.ngeom, dtype=bool)
        self._carried = self._robot_geom.copy()
        """The robot's geoms and the fruit held in the cup (`hold`)."""
        self._rest = np.zeros(model.ngeom, dtype=bool)
        """What the held fruit rested on when the cup took it (`hold`), until `leave_rest`."""
        self._held = -1
        self.attempt = ContactTally()
        self.total = ContactTally()
        self.last_hit: tuple[str, str] | None = None
        """(robot geom, other) of an unexpected contact in the last step, None if there was none."""

    def allow(self, geom_ids: set[int]) -> None:
        self.allowed_geoms = set(geom_ids)
        self._refresh()

    def hold(self, geom_id: int | None, data: mujoco.MjData | None = None) -> None:
        """The fruit geom now in the cup, off its stem (None: nothing held): it moves with the
        robot, and its contacts with anything but the robot count as the robot's, except,
        until `leave_rest`, with what it rests on or against now (within RESTING_M, given
        `data`: an orange 1 mm over its shelf board sags onto it in the cup as it is drawn
        back; the way back is planned to lift it clear, `StanceSearch.way_back_clear`)."""
        self._carried = self._robot_geom.copy()
        self._rest[:] = False
        self._held = -1 if geom_id is None else int(geom_id)
        if geom_id is not None:
            self._carried[geom_id] = True
            if data is not None:
                self._rest[list(self._near(geom_id, data, RESTING_M))] = True

    def leave_rest(self) -> None:
        """The held fruit is off what it rested on: its contacts with that count from now."""
        self._rest[:] = False

    def _near(self, geom_id: int, data: mujoco.MjData, within: float) -> set[int]:
        """The geoms other than the robot's and `geom_id` closer than `within` to it."""
        model = self.world.model
        out = set()
        for g in np.flatnonzero(~self._robot_geom):
            if g == geom_id or not (model.geom_contype[g] or model.geom_conaffinity[g]):
                continue
            if mujoco.mj_geomDistance(model, data, geom_id, int(g), within, None) < within:
                out.add(int(g))
        return out

    def add_payload(self, geom_id: int) -> None:
        """A fruit now in the robot's own bin: touching it is not an obstacle contact."""
        self.payload_geoms.add(geom_id)
        self._refresh()

    def _refresh(self) -> None:
        self._ignored[:] = False
        self._ignored[list(self.allowed_geoms | self.payload_geoms)] = True

    def new_attempt(self) -> ContactTally:
        """Close the current attempt's tally (added to the total) and start a fresh one."""
        done = self.attempt
        self.total.merge(done)
        self.attempt = ContactTally()
        return done

    def update(self, data: mujoco.MjData) -> None:
        """Tally this step's robot contacts (`robot_hits`: this runs every physics step)."""
        self.last_hit = None
        if data.ncon == 0:
            return
        con = data.contact
        g1, g2, dist = con.geom1, con.geom2, con.dist
        hit = np.empty(len(dist), dtype=bool)
        flags = (self._robot_geom, self._carried, self._ignored, self._rest)
        if robot_hits(g1, g2, dist, *flags, self._held, hit) == 0:
            return
        other = np.where(self._carried[g1], g2, g1)
        self.attempt.steps_in_contact += 1
        self.attempt.max_penetration_m = max(
            self.attempt.max_penetration_m, float(-dist[hit].min())
        )
        model = self.world.model
        for k in np.flatnonzero(hit):
            g = int(other[k])
            name = model.geom(g).name or model.body(model.geom_bodyid[g]).name
            self.attempt.touched.add(name)
            if self.last_hit is None:
                mine = int(g1[k] if g == g2[k] else g2[k])
                self.last_hit = (model.geom(mine).name, name)
                if self.attempt.first is None:
                    self.attempt.first = (float(data.time), *self.last_hit)
