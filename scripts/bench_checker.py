"""Validity-check speed: compiled `SphereChecker` vs the Pinocchio + coal reference, side by side.

    .venv/bin/python scripts/bench_checker.py [--mbm DIR] [--problems 3] [--configs 20000]

For each public MBM scenario (UR5 + gripper as 40 spheres, 7-12 obstacles per problem) and a few
of its problems' obstacle sets: microseconds per configuration for one batched call (uniform
random configurations, about half in collision, and collision-free ones only, which are the
expensive case: nothing exits early), for one `valid_one` call per configuration, and for the
coal reference (one `computeCollisions` per configuration, the way OMPL's baseline checks). Each
figure is the best of `--repeats` runs; the ratios are what to read on a shared machine.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from importlib.metadata import version
from pathlib import Path

import numpy as np

from picksim.planner.collision.coal_reference import CoalChecker
from picksim.planner.collision.sphere_checker import SphereChecker
from picksim.planner.formats.mbm import load_scenario

DEFAULT_MBM = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "mbm"
IGNORE = [("fts_robotside", "wrist_2_link")]
SCENARIOS = ("table_pick", "bookshelf_small", "box")


def cpu_model() -> str:
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            return line.split(":", 1)[1].strip()
    return platform.processor() or "unknown CPU"


def best_us(run: Callable[[], object], n: int, repeats: int) -> float:
    """Best wall time of `repeats` runs, in microseconds per configuration."""
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        run()
        best = min(best, time.perf_counter() - start)
    return best / n * 1e6


def measure(ours: SphereChecker, coal: CoalChecker, qs: np.ndarray, repeats: int) -> list[float]:
    """The table's figures for one obstacle set."""
    free = qs[ours.valid(qs)]
    few, few_free = qs[: len(qs) // 10], free[: len(qs) // 10]
    return [
        best_us(lambda: ours.valid(qs), len(qs), repeats),
        best_us(lambda: ours.valid(free), len(free), repeats),
        best_us(lambda: ours.clearance(free), len(free), repeats),
        best_us(lambda: [ours.valid_one(q) for q in few], len(few), repeats),
        best_us(lambda: coal.valid(few), len(few), 1),
        best_us(lambda: coal.valid(few_free), len(few_free), 1),
        len(free) / len(qs),
    ]


def bench_scenario(name: str, args: argparse.Namespace, base: SphereChecker) -> list[float]:
    """Mean figures over the scenario's first `args.problems` obstacle sets."""
    rng = np.random.default_rng(args.seed)
    rows = []
    for problem in load_scenario(args.mbm / f"{name}.json").problems[: args.problems]:
        coal = CoalChecker.from_urdf(
            args.mbm / "ur5_spherized.urdf", args.mbm / "ur5.srdf", IGNORE, problem.obstacles
        )
        qs = rng.uniform(-np.pi, np.pi, (args.configs, 6))
        rows.append(measure(base.with_obstacles(problem.obstacles), coal, qs, args.repeats))
    return list(np.mean(rows, axis=0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mbm", type=Path, default=DEFAULT_MBM)
    parser.add_argument("--problems", type=int, default=3)
    parser.add_argument("--configs", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    base = SphereChecker.from_urdf(args.mbm / "ur5_spherized.urdf", args.mbm / "ur5.srdf", IGNORE)
    base.valid(np.zeros((1, 6)))  # compile (or load the numba cache) outside the timings
    base.clearance(np.zeros((1, 6)))
    base.valid_one(np.zeros(6))
    cores = len(os.sched_getaffinity(0))
    print(f"machine: {cpu_model()}, {cores} cores, load average {os.getloadavg()[0]:.2f}")
    versions = ", ".join(f"{p} {version(p)}" for p in ("numpy", "numba", "pin", "coal"))
    print(f"python {platform.python_version()}, {versions}")
    print(f"{len(base.robot.spheres)} spheres, {len(base.groups.pairs)} self pairs; {args.problems}"
          f" problems x {args.configs} random configurations per scenario; best of"
          f" {args.repeats}; us per configuration\n")  # fmt: skip
    head = ("scenario", "free", "batch", "batch free", "clear free", "single", "coal", "coal free")
    print("| " + " | ".join(head) + " | coal/batch | coal/single |")
    print("|" + "---|" * (len(head) + 2))
    for name in SCENARIOS:
        batch, batch_free, clear, single, coal, coal_free, frac = bench_scenario(name, args, base)
        cells = [f"{v:.2f}" for v in (batch, batch_free, clear, single, coal, coal_free)]
        ratios = f"{coal_free / batch_free:.0f}x | {coal / single:.1f}x"
        print(f"| {name} | {frac:.0%} | " + " | ".join(cells) + f" | {ratios} |")
    print("\nbatch: valid() on N random rows; free: only collision-free rows; clear: clearance();")
    print("single: valid_one() per row; coal: CoalChecker.valid (computeCollisions per row);")
    print("coal/batch = coal free / batch free; coal/single = coal / single.")


if __name__ == "__main__":
    main()
