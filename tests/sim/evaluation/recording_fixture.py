"""A short synthetic recording with known joint positions, fruit poses and failure events,
for the tests of failure snapshots (a real failing episode takes tens of seconds)."""

from __future__ import annotations

import mujoco
import numpy as np

from picksim.sim.recording.recording import EpisodeRecorder
from picksim.sim.world import World

RATE_HZ = 25.0
SAMPLES = 40


def joints_at(world: World, k: int) -> np.ndarray:
    """The robot's joint positions logged at sample k (time k / RATE_HZ)."""
    q = world.start_configuration().copy()
    q[0] += 0.02 * k  # the base drives along x
    q[4] -= 0.01 * k  # the shoulder lifts
    return q


def fruit_z_at(world: World, fruit: str, k: int) -> float:
    z0 = next(f.pos[2] for f in world.scene.fruit if f.name == fruit)
    return z0 - 0.005 * k  # one fruit sinks


def write_recording(world: World, path, events: list[tuple[float, str]]) -> None:
    """SAMPLES states at RATE_HZ (joints_at, the first fruit sinking) and the events."""
    recorder = EpisodeRecorder(world, path, rate_hz=RATE_HZ)
    data = world.new_data()
    fruit = world.scene.fruit[0].name
    adr = int(world.model.joint(f"fruit/{fruit}").qposadr[0])
    for k in range(SAMPLES):
        data.time = k / RATE_HZ
        data.qpos[world.qpos_adr] = joints_at(world, k)
        data.qpos[adr + 2] = fruit_z_at(world, fruit, k)
        mujoco.mj_kinematics(world.model, data)
        recorder.step(data)
    for t, text in events:
        recorder.event(t, text, "WARN")
    recorder.close()
