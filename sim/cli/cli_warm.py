"""`picksim warm`: compile and cache every numba kernel an episode uses, now (`make install`
runs it), so that the first episode after an install does not pay for compilation.

It runs a one-fruit episode of the default scene without recording (the kernels compile on
first call and numba caches them beside their modules), then the visiting orders on a small
cost matrix (`exact`'s Held-Karp is compiled only when it runs).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from picksim.planner.pick.order import ORDERS
from picksim.sim.evaluation.episode_job import run_pick
from picksim.sim.scene_source import DEFAULT_SCENE, DEFAULT_SEED


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("warm", help="compile and cache the numba kernels (make install runs it)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    cost = np.array([[0.0, 1.0, 2.0], [1.0, 0.0, 1.5], [2.0, 1.5, 0.0]])
    for order in ORDERS.values():
        order(cost[0], cost, 0)
    run_pick(DEFAULT_SCENE, DEFAULT_SEED, "de-astar", fruits=1)
    print(f"numba kernels compiled and cached in {time.perf_counter() - t0:.0f} s")
    return 0
