"""Benchmark of the picking episode (issue targets: a 10-fruit orchard episode <= 30 s wall on
one core with planning and recording; success over reachable fruit >= 90% and zero contacts over
orchard seeds).

Prints, per seed: fruit, reachable, picked, contacts, sim and wall seconds, real-time factor and
the `.rrd` size per simulated minute; then the totals, the baseline (the same episode without
recording, in the same run) and the machine.

    .venv/bin/python scripts/bench_episode.py --seeds 0:5 --fruits 10
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from picksim.sim import provenance
from picksim.sim.evaluation.episode_job import process_robot, run_pick


def run_one(seed: int, fruits: int, record: bool, planner: str) -> dict:
    t0 = time.perf_counter()
    size = 0
    with tempfile.TemporaryDirectory() as tmp:
        rrd = Path(tmp) / "e.rrd" if record else None
        m = run_pick("orchard", seed, planner, fruits, rrd_path=rrd)
        if rrd is not None:
            size = os.path.getsize(rrd)
    wall = time.perf_counter() - t0
    sim_t = m["sim_time_s"]
    return {
        "seed": seed,
        "fruit": m["fruits_total"],
        "reachable": m["fruits_reachable"],
        "picked": m["fruits_picked"],
        "contacts": m["robot_obstacle_contacts"],
        "sim_s": sim_t,
        "wall_s": wall,
        "rtf": sim_t / wall,
        "mb_per_sim_min": size / 1e6 / (sim_t / 60) if sim_t > 0 and record else 0.0,
        "reasons": [f["reason"] for f in m["fruit"] if not f["picked"]],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="0:3", help="half-open range A:B")
    ap.add_argument("--fruits", type=int, default=10)
    ap.add_argument("--planner", default="de-astar")
    args = ap.parse_args()
    a, b = (int(x) for x in args.seeds.split(":"))
    print(
        f"machine: {provenance.host()['cpu']}, {provenance.host()['cores']} cores; "
        f"{', '.join(f'{k} {v}' for k, v in provenance.versions().items())}"
    )
    process_robot()  # loaded once per process: outside every timed episode, baseline included
    base = run_one(a, args.fruits, record=False, planner=args.planner)
    print(
        f"baseline (seed {a}, no recording): wall {base['wall_s']:.1f} s, sim {base['sim_s']:.1f} s"
    )
    print("seed fruit reachable picked contacts  sim_s  wall_s   rtf  MB/sim-min")
    rows = []
    for seed in range(a, b):
        r = run_one(seed, args.fruits, record=True, planner=args.planner)
        rows.append(r)
        print(
            f"{seed:4d} {r['fruit']:5d} {r['reachable']:9d} {r['picked']:6d} "
            f"{r['contacts']:8d} {r['sim_s']:6.1f} {r['wall_s']:7.1f} {r['rtf']:5.1f} "
            f"{r['mb_per_sim_min']:10.2f}"
        )
    reach = sum(r["reachable"] for r in rows)
    picked = sum(r["picked"] for r in rows)
    print(
        f"total: picked {picked}/{sum(r['fruit'] for r in rows)} fruit, "
        f"success over reachable {picked / reach if reach else 0:.1%} ({picked}/{reach}), "
        f"contacts {sum(r['contacts'] for r in rows)}, "
        f"median wall {sorted(r['wall_s'] for r in rows)[len(rows) // 2]:.1f} s "
        f"(recording overhead vs baseline seed {a}: "
        f"{rows[0]['wall_s'] / base['wall_s']:.2f}x)"
    )
    reasons: dict[str, int] = {}
    for r in rows:
        for why in r["reasons"]:
            key = why.split(" (")[0][:70]
            reasons[key] = reasons.get(key, 0) + 1
    for why, n in sorted(reasons.items(), key=lambda kv: -kv[1]):
        print(f"  {n:3d} x {why}")


if __name__ == "__main__":
    main()
