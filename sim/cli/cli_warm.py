"""`picksim warm`: compile and cache every numba kernel an episode uses, now (`make install`
runs it), so that the first episode after an install does not pay for compilation.

It runs a one-fruit episode of the default scene without recording (the kernels compile on
first call and numba caches them beside their modules), then the visiting orders on a small
cost matrix (`exact`'s Held-Karp is compiled only when it runs). Meanwhile a second process
plans one arm path on the same scene, so the arm planner's kernels (sphere collision, lattice
search: about 43 s of compilation alone) compile on the other core while the episode compiles
the rest: 66 -> 48 s here on 2 cores, the first episode after it as fast as a warm one.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time

import numpy as np

from picksim.planner.pick.order import ORDERS
from picksim.sim.evaluation.episode_job import process_robot, run_pick
from picksim.sim.scene_source import DEFAULT_SCENE, DEFAULT_SEED, resolve_scene

_HELPER = "from picksim.sim.cli.cli_warm import warm_arm_planning; warm_arm_planning()"


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("warm", help="compile and cache the numba kernels (make install runs it)")
    p.set_defaults(func=run)


def warm_arm_planning() -> None:
    """Plan one arm path (home to the reach pose) at the default scene's start: compiles the
    kernels of the arm planner and its collision checks."""
    from picksim.planner.pick.pick_planner import PickPlanner

    robot = process_robot()
    scene = resolve_scene(DEFAULT_SCENE, DEFAULT_SEED)
    b = scene.base_start
    planner = PickPlanner(robot, scene, "de-astar", DEFAULT_SEED)
    planner.arm_path(robot.configuration(b.x, b.y, b.yaw), robot.reach_arm_q, list(scene.fruit),
                     None)  # fmt: skip


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    helper = subprocess.Popen([sys.executable, "-c", _HELPER])
    try:
        cost = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 1.5], [2.0, 1.5, 0.0]])
        for order in ORDERS.values():
            order(cost[0], cost, 0)
        run_pick(DEFAULT_SCENE, DEFAULT_SEED, "de-astar", fruits=1)
    finally:
        code = helper.wait()
    if code != 0:  # not fatal: those kernels then compile on first use
        sys.stderr.write(f"picksim: warning: the arm-planning warm-up process exited {code}\n")
    print(f"numba kernels compiled and cached in {time.perf_counter() - t0:.0f} s")
    return 0
