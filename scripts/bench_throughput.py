"""Picking throughput: nearest-first against the optimised visiting orders, paired on the same
orchard seeds, with the raw physics time measured in the same run.

Per order: episodes, picked/reachable, episodes with robot contacts, simulated episode time
(mean and worst), cycle time per picked fruit with base and arm only (mean and worst
episode), picks per hour (mean and worst), base drives per picked fruit, the episode's seconds
of arm motion and of the rest (drives, waits), wall time over the raw `mj_step` time of the
same simulated duration (mean and worst; recording on with --record). Then, per order against
each baseline run (nearest-first sharing stances greedily; nearest-first with a drive per
fruit, picksim before stance sharing and the issue's "before") on the same seeds: the cut in
episode time (mean, worst seed), on how many seeds it is shorter, and the cut it would make if
nothing but its arm's motions took time (the ceiling of what driving less can give); then, per
planned order, what the order is worth by the visit plan's own estimate (its driving against
nearest-first over the same stances) beside the episode time it measured saved. The
issue's targets are printed beside the figures they judge, then the reasons of every fruit
not picked.

The raw `mj_step` time: the seed's world, the robot holding its start pose, 2000 steps timed,
per step, times the episode's simulated steps (the issue's measure); the fruit hanging still
then sleep (`sim.world.SLEEP`), and the same raw time with sleeping off (every fruit simulated,
the issue's measure when it was filed) is printed beside it. An episode's own steps
cost more than that (by its end 16 fruit lie in the bin, ~30 contacts), so the time spent
inside `mj_step` during the episode is measured too, and wall over it is the overhead factor:
what planning, Python and recording add to the physics actually run. Run with --workers 1
for wall figures (two episodes at once on two cores share the memory bus and the caches).

    .venv/bin/python scripts/bench_throughput.py --seeds 7100:7150 --orders nearest-each exact
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from collections import Counter
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import mujoco
import numpy as np

from picksim.sim import provenance
from picksim.sim.evaluation.episode_job import process_robot, run_pick
from picksim.sim.scene_source import resolve_scene
from picksim.sim.world import SLEEP, build_world

RAW_STEPS = 2000
BASELINES = {
    "nearest": "nearest-first (stances shared greedily)",
    "nearest-each": "nearest-first with a drive per fruit (the issue's baseline, ccef6d5's way)",
}
"""The orders the others are measured against, each in its own table when it is run."""


def raw_step_seconds(seed: int, sleep: bool = True) -> tuple[float, float]:
    """Seconds per `mj_step` of the orchard seed's world, the robot holding its start pose,
    and the model's time step; `sleep=False`: with MuJoCo's sleeping off (every hanging fruit
    simulated, as the model was before it slept: the issue's measure at ccef6d5)."""
    world = build_world(resolve_scene("orchard", seed), process_robot())
    if not sleep:
        world.model.opt.enableflags &= ~SLEEP
    data = world.new_data()
    for _ in range(100):
        mujoco.mj_step(world.model, data)
    t0 = time.perf_counter()
    for _ in range(RAW_STEPS):
        mujoco.mj_step(world.model, data)
    return (time.perf_counter() - t0) / RAW_STEPS, world.model.opt.timestep


def episode(job: tuple[int, str, int | None, bool]) -> dict:
    seed, order, fruits, record = job
    stepped = [0.0]
    real_step = mujoco.mj_step

    def timed_step(*args):
        t = time.perf_counter()
        real_step(*args)
        stepped[0] += time.perf_counter() - t

    mujoco.mj_step = timed_step  # this worker process only; every caller steps through it
    try:
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            rrd = Path(tmp) / "episode.rrd" if record else None
            m = run_pick("orchard", seed, "de-astar", fruits, rrd_path=rrd, order=order)
            wall = time.perf_counter() - t0
    finally:
        mujoco.mj_step = real_step
    per_step, timestep = raw_step_seconds(seed)
    awake, _ = raw_step_seconds(seed, sleep=False)
    raw, raw_awake = (x * m["sim_time_s"] / timestep for x in (per_step, awake))
    return {"seed": seed, "order": order, "m": m, "wall": wall, "raw": raw,
            "raw_awake": raw_awake, "steps": stepped[0]}  # fmt: skip


def _arm_s(m: dict) -> float:
    """The episode's seconds of arm motion (every fruit's `arm_time_s`)."""
    return float(sum(f["arm_time_s"] for f in m["fruit"]))


def _mean_worst(values: list[float], worst=max) -> str:
    values = [v for v in values if v is not None]
    return f"{np.mean(values):.2f} ({worst(values):.2f})" if values else "-"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", default="7100:7110", help="half-open range A:B")
    ap.add_argument("--orders", nargs="+", default=["nearest", "two-opt", "de"])
    ap.add_argument("--fruits", type=int, default=None)
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--record", action="store_true", help="record every episode (.rrd)")
    ap.add_argument("--json", type=Path, default=None,
                    help="also write every episode's metrics (and its wall, raw and in-episode "
                         "mj_step seconds) to this file, for paired analyses")  # fmt: skip
    args = ap.parse_args()
    if args.json is not None and not args.json.parent.is_dir():
        ap.error(f"--json: no folder {args.json.parent}")
    a, b = (int(x) for x in args.seeds.split(":"))
    host = provenance.host()
    print(f"machine: {host['cpu']}, {host['cores']} cores; git {provenance.git_revision()}; "
          f"{', '.join(f'{k} {v}' for k, v in provenance.versions().items())}")  # fmt: skip
    jobs = [(s, o, args.fruits, args.record) for s in range(a, b) for o in args.orders]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(episode, jobs))
    by = {(r["seed"], r["order"]): r for r in rows}
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))
    print(f"\norchard seeds {a}:{b}, recording {'on' if args.record else 'off'}, "
          f"{args.workers} worker(s)\n")  # fmt: skip
    head = [
        "order", "episodes", "picked/reachable", "contact episodes", "episode s",
        "cycle s with base (target <= 7.0)", "cycle s arm only (target <= 5.0)",
        "picks/h (target >= 500)", "drives per pick", "arm s / rest s per episode",
        "wall / raw mj_step (target <= 2)", "wall / raw mj_step, no fruit asleep",
        "wall / the episode's mj_step",
    ]  # fmt: skip
    print("| " + " | ".join(head) + " |\n|" + "---|" * len(head))
    for o in args.orders:
        ms = [by[(s, o)]["m"] for s in range(a, b)]
        cyc = [m["cycle_time_s"] for m in ms]
        picked = sum(m["fruits_picked"] for m in ms)
        cells = [
            o,
            str(len(ms)),
            f"{picked}/{sum(m['fruits_reachable'] for m in ms)}",
            str(sum(m["robot_obstacle_contacts"] > 0 for m in ms)),
            _mean_worst([m["sim_time_s"] for m in ms]),
            _mean_worst([c["with_base"] for c in cyc]),
            _mean_worst([c["arm_only"] for c in cyc]),
            _mean_worst([m["picks_per_hour"] for m in ms], min),
            f"{sum(m['base_drives'] for m in ms) / max(picked, 1):.2f}",
            f"{np.mean([_arm_s(m) for m in ms]):.1f} / "
            f"{np.mean([m['sim_time_s'] - _arm_s(m) for m in ms]):.1f}",
            _mean_worst([by[(s, o)]["wall"] / by[(s, o)]["raw"] for s in range(a, b)]),
            _mean_worst([by[(s, o)]["wall"] / by[(s, o)]["raw_awake"] for s in range(a, b)]),
            _mean_worst([by[(s, o)]["wall"] / by[(s, o)]["steps"] for s in range(a, b)]),
        ]
        print("| " + " | ".join(cells) + " |")
    for base in (name for name in BASELINES if name in args.orders):
        print(f"\nepisode time against {BASELINES[base]}, same seeds (target: >= 25% shorter)\n")
        print("| order | mean cut | worst seed's cut | seeds shorter / longer | the cut if it "
              "spent 0 s but its arm's: mean (worst seed) |\n|---|---|---|---|---|")  # fmt: skip
        before = [by[(s, base)]["m"]["sim_time_s"] for s in range(a, b)]
        for o in args.orders:
            if o in BASELINES:
                continue
            cut = [1 - by[(s, o)]["m"]["sim_time_s"] / t for s, t in zip(range(a, b), before)]
            bound = [1 - _arm_s(by[(s, o)]["m"]) / t for s, t in zip(range(a, b), before)]
            shorter = sum(c > 0 for c in cut)
            longer = sum(c < 0 for c in cut)
            print(f"| {o} | {np.mean(cut):.1%} | {min(cut):.1%} | {shorter} / {longer} | "
                  f"{np.mean(bound):.1%} ({min(bound):.1%}) |")  # fmt: skip
        print("\n(an order changes the drives, the waits and, through the stances, the arm's "
              "time; the last column is what no order reaches: every drive and wait gone, the "
              "arm's time as this order's)")  # fmt: skip
    _plan_table(by, args.orders, a, b)
    print("\nfruit not picked, by reason (every order):\n")
    for o in args.orders:
        reasons = Counter(
            f["reason"].split(" (")[0]
            for s in range(a, b)
            for f in by[(s, o)]["m"]["fruit"]
            if not f["picked"]
        )
        print(f"{o}: " + ("; ".join(f"{n} x {why}" for why, n in reasons.most_common()) or "none"))
    print("\nper episode: seed order picked/reachable sim_s wall_s raw_mj_step_s "
          "raw_mj_step_awake_s episode_mj_step_s")  # fmt: skip
    for r in rows:
        m = r["m"]
        print(f"{r['seed']} {r['order']} {m['fruits_picked']}/{m['fruits_reachable']} "
              f"{m['sim_time_s']:.1f} {r['wall']:.1f} {r['raw']:.1f} {r['raw_awake']:.1f} "
              f"{r['steps']:.1f}")  # fmt: skip


def _plan_table(by: dict, orders: list[str], a: int, b: int) -> None:
    """What each planned order is worth by the visit plan's own estimate (its driving time
    against nearest-first over the same stances and costs), beside the episode time it saved
    against the "nearest" run: how much of the measured cut the order itself explains."""
    planned = [o for o in orders if by[(a, o)]["m"]["visit_plan"]["stances"] is not None]
    if not planned:
        return
    print("\nthe order by the visit plan's estimate (driving over the planned stances), beside "
          "what the episode measured\n")  # fmt: skip
    print("| order | planned stances | estimated driving s, this order / nearest-first | "
          "estimated saving, share of nearest's episode | measured saving vs nearest s: mean "
          "(sd) | correlation of the two over seeds |\n|---|---|---|---|---|---|")  # fmt: skip
    seeds = range(a, b)
    for o in planned:
        plans = [by[(s, o)]["m"]["visit_plan"] for s in seeds]
        est = np.array([p["nearest_drive_s"] - p["drive_s"] for p in plans])
        cells = [o, f"{np.mean([p['stances'] for p in plans]):.1f}",
                 f"{np.mean([p['drive_s'] for p in plans]):.1f} / "
                 f"{np.mean([p['nearest_drive_s'] for p in plans]):.1f}"]  # fmt: skip
        if "nearest" in orders:
            before = np.array([by[(s, "nearest")]["m"]["sim_time_s"] for s in seeds])
            saved = before - np.array([by[(s, o)]["m"]["sim_time_s"] for s in seeds])
            corr = np.corrcoef(est, saved)[0, 1] if est.std() > 0 and saved.std() > 0 else np.nan
            cells += [f"{est.mean():.2f} s ({np.mean(est / before):.1%})",
                      f"{saved.mean():.2f} ({saved.std():.2f})", f"{corr:.2f}"]  # fmt: skip
        else:
            cells += [f"{est.mean():.2f} s", "(no nearest run)", ""]
        print("| " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
