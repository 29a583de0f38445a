"""Benchmark of `picksim eval`'s backends (issue targets: 2 workers >= 1.8x one worker on the
same 20 episodes; Ray overhead <= 10% over 40 episodes on this machine).

Runs the same episodes (orchard, `--fruits K`, seeds from 0) through `run_specs`:
1. local pool, 1 worker vs 2 workers (speed-up = wall_1 / wall_2);
2. local pool vs Ray, both with 2 workers (overhead = wall_ray / wall_local - 1, Ray's start-up
   included, as a user pays it; also shown without it).
Prints the absolute walls, the sum of per-episode walls (the work), and the machine. Every run
must give the same episode metrics (checked; timings excluded).

    .venv/bin/python scripts/bench_eval.py --episodes 20 --ray-episodes 40 --fruits 4
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from picksim.sim import provenance
from picksim.sim.evaluation.episode_job import EpisodeSpec
from picksim.sim.evaluation.episode_metrics import TIMING_KEYS
from picksim.sim.evaluation.eval_backends import ONE_THREAD, run_specs


def timed(specs: list[EpisodeSpec], backend: str, workers: int) -> tuple[float, float, dict, float]:
    """Wall seconds, summed episode seconds, stable metrics by key, Ray start-up seconds."""
    results: dict[str, dict] = {}
    startup = 0.0
    t0 = time.perf_counter()
    if backend == "ray":
        import ray

        os.environ.update(ONE_THREAD)  # as run_ray does for a local Ray
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
        startup = time.perf_counter() - t0
    try:
        run_specs(specs, backend, workers, lambda r: results.__setitem__(r["key"], r))
    finally:
        if backend == "ray":
            import ray

            ray.shutdown()
    wall = time.perf_counter() - t0
    bad = [k for k, r in results.items() if r["status"] != "ok"]
    if bad or len(results) != len(specs):
        raise SystemExit(f"episodes failed or missing: {bad}")
    work = sum(r["metrics"]["wall_time_s"] for r in results.values())
    stable = {
        k: {m: v for m, v in r["metrics"].items() if m not in TIMING_KEYS}
        for k, r in results.items()
    }
    return wall, work, stable, startup


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=20, help="episodes of the 1-vs-2 comparison")
    ap.add_argument("--ray-episodes", type=int, default=40, help="episodes of local vs Ray")
    ap.add_argument("--fruits", type=int, default=4, help="fruit per episode")
    ap.add_argument("--planner", default="de-astar")
    ap.add_argument("--rounds", type=int, default=2, help="local/Ray alternations")
    ap.add_argument("--skip-workers", action="store_true", help="only local vs Ray")
    args = ap.parse_args()
    host = provenance.host()
    print(f"machine: {host['cpu']}, {host['cores']} cores, {host['platform']}")

    def specs(n: int) -> list[EpisodeSpec]:
        return [EpisodeSpec("orchard", s, args.planner, args.fruits) for s in range(n)]

    if not args.skip_workers:
        workers_table(args, specs)
    ray_table(args, specs)


def workers_table(args, specs) -> None:
    w1, work1, m1, _ = timed(specs(args.episodes), "local", 1)
    w2, work2, m2, _ = timed(specs(args.episodes), "local", 2)
    assert m1 == m2, "1 and 2 workers gave different metrics"
    print(f"\n{args.episodes} episodes (orchard, {args.fruits} fruit, {args.planner}), local pool")
    print("workers   wall s   sum of episode walls s")
    print(f"      1 {w1:8.1f} {work1:10.1f}")
    print(f"      2 {w2:8.1f} {work2:10.1f}")
    print(f"speed-up 2 vs 1 workers: {w1 / w2:.2f}x (target >= 1.8x)")


def ray_table(args, specs) -> None:
    n, rounds = args.ray_episodes, args.rounds
    print(f"\n{n} episodes, 2 workers, local and Ray alternating ({rounds} rounds)")
    print("round backend   wall s   sum of episode walls s")
    ratios, ratios_no_start = [], []
    for k in range(args.rounds):
        wl, workl, ml, _ = timed(specs(args.ray_episodes), "local", 2)
        wr, workr, mr, start = timed(specs(args.ray_episodes), "ray", 2)
        assert ml == mr, "Ray and the local pool gave different metrics"
        print(f"{k:5d} local   {wl:8.1f} {workl:10.1f}")
        print(f"{k:5d} ray     {wr:8.1f} {workr:10.1f}   (ray.init {start:.1f} s)")
        ratios.append(wr / wl)
        ratios_no_start.append((wr - start) / wl)
    med, med_ns = statistics.median(ratios), statistics.median(ratios_no_start)
    print(
        f"Ray overhead (median of rounds): {100 * (med - 1):+.1f}% with start-up, "
        f"{100 * (med_ns - 1):+.1f}% without (target <= 10%); per round: "
        + ", ".join(f"{100 * (r - 1):+.1f}%" for r in ratios)
    )


if __name__ == "__main__":
    main()
