"""The first episode: the robot holds its start pose while MuJoCo steps the scene.

It proves the whole pipeline (scene + robot compiled, physics stable, nothing touching, a
recording and metrics written) before the picking episode replaces it as the main job.
"""

from __future__ import annotations

import time

import mujoco
import numpy as np

from picksim.sim.errors import InputError
from picksim.sim.recording.recording import EpisodeRecorder
from picksim.sim.world import World

CONTACT_TOLERANCE_M = 0.0
"""A contact counts when MuJoCo reports penetration (dist < 0) or touching (dist <= 0)."""


def check_start(world: World, data: mujoco.MjData) -> None:
    """Refuse a start pose in which the robot touches anything (InputError names the pair)."""
    touching = [c for c in world.robot_contacts(data) if c[2] <= CONTACT_TOLERANCE_M]
    if touching:
        mine, other, dist = touching[0]
        raise InputError(
            f"start pose in collision: robot geom '{mine}' touches '{other}' "
            f"(penetration {max(0.0, -dist):.4f} m, {len(touching)} contact(s))"
        )
    q = data.qpos[world.qpos_adr]
    problems = world.robot.limits.violations(q)
    if problems:
        raise InputError(f"start pose out of joint limits: {problems[0]}")


def run_hold(world: World, duration_s: float, recorder: EpisodeRecorder | None) -> dict:
    """Step `duration_s` seconds with the servos holding the start pose; return metrics."""
    model = world.model
    data = world.new_data()
    check_start(world, data)
    q0 = data.qpos[world.qpos_adr].copy()
    fruit0 = _fruit_positions(world, data)
    if recorder is not None:
        recorder.log_static()
        recorder.event(0.0, f"holding start pose for {duration_s:g} s")
        recorder.step(data)
    contact_steps = 0
    max_penetration = 0.0
    t0 = time.perf_counter()
    steps = int(round(duration_s / model.opt.timestep))
    for _ in range(steps):
        mujoco.mj_step(model, data)
        contacts = world.robot_contacts(data)
        if contacts:
            contact_steps += 1
            max_penetration = max(max_penetration, -min(c[2] for c in contacts))
        if recorder is not None:
            recorder.step(data)
    wall = time.perf_counter() - t0
    drift = float(np.abs(data.qpos[world.qpos_adr] - q0).max())
    fruit_drift = float(np.abs(_fruit_positions(world, data) - fruit0).max(initial=0.0))
    if recorder is not None:
        recorder.event(float(data.time), f"done: max joint drift {drift:.2e}")
    return {
        "sim_time_s": float(data.time),
        "sim_wall_time_s": wall,
        "real_time_factor": float(data.time) / wall if wall > 0 else None,
        "steps": steps,
        "max_joint_drift": drift,
        "max_fruit_drift_m": fruit_drift,
        "robot_contact_steps": contact_steps,
        "max_penetration_m": max(0.0, max_penetration),
        "mujoco_warnings": int(data.warning.number.sum()),
    }


def _fruit_positions(world: World, data: mujoco.MjData) -> np.ndarray:
    ids = [b for b in range(world.model.nbody) if world.model.body(b).name.startswith("fruit/")]
    return data.xpos[ids].copy() if ids else np.zeros((0, 3))
