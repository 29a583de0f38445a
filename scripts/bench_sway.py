"""Moving fruit: success and replans against sway amplitude (the paper's moving target).

.venv/bin/python scripts/bench_sway.py --seeds 0:3 --fruits 5 --amplitudes 0 0.02 0.05
"""

from __future__ import annotations

import argparse
import time

from picksim.sim import provenance
from picksim.sim.evaluation.episode_job import run_pick


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0:3")
    ap.add_argument("--fruits", type=int, default=5)
    ap.add_argument("--amplitudes", type=float, nargs="+", default=[0.0, 0.02, 0.05])
    args = ap.parse_args()
    a, b = (int(x) for x in args.seeds.split(":"))
    print(f"machine: {provenance.host()['cpu']}, {provenance.host()['cores']} cores")
    print("amplitude_m  fruit  reachable  picked  success_reachable  replans  contacts  wall_s")
    for amp in args.amplitudes:
        fruit = reach = picked = replans = contacts = 0
        t0 = time.perf_counter()
        for seed in range(a, b):
            m = run_pick("orchard", seed, "de-astar", args.fruits, sway_m=amp)
            fruit += m["fruits_total"]
            reach += m["fruits_reachable"]
            picked += m["fruits_picked"]
            replans += m["replans"]
            contacts += m["robot_obstacle_contacts"]
        rate = picked / reach if reach else 0.0
        print(
            f"{amp:11.3f} {fruit:6d} {reach:10d} {picked:7d} {rate:18.1%} {replans:8d} "
            f"{contacts:9d} {time.perf_counter() - t0:7.1f}"
        )


if __name__ == "__main__":
    main()
