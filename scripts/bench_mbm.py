"""MotionBenchMaker UR5: our planners against OMPL RRTConnect + simplifyMax, side by side.

Runs every scenario file it finds in ../shared/benchmarks/mbm (or --mbm-dir) with `de-astar`
(the product default), `improved-astar` (its lattice search alone), `rrt-connect` (its fallback
stage alone) and `ompl-rrtconnect`, interleaved per problem on the same checker, then prints:
the per-scenario table (the reference layout), the targets (solved, within 1 s, median total
time and mean length as ratios to OMPL's, re-check failures), the ablation of de-astar's stages
(lattice A* raw, RRT-Connect where the lattice stalled, + shortcut, + DE, + tighten;
cumulative time), and
the classic lattice A* (`astar`) on the first --astar-limit problems with a 1 s budget.

    .venv/bin/python scripts/bench_mbm.py [--limit N] [--time-limit S] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from picksim.sim import provenance
from picksim.sim.cli.cli_mbm_bench import bench, machine_line, summary, write_csv

MBM = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "mbm"
OURS, OMPL = "de-astar", "ompl-rrtconnect"
NOT_SCENARIOS = ("validity",)


def scenarios(mbm: Path) -> list[str]:
    """Every scenario file of the MBM folder, by name."""
    return sorted(p.stem for p in mbm.glob("*.json") if p.stem not in NOT_SCENARIOS)


def _args(mbm: Path, scenario: str, out: Path, limit: int | None, seconds: float):
    return argparse.Namespace(
        problems=mbm / f"{scenario}.json", urdf=mbm / "ur5_spherized.urdf",
        srdf=mbm / "ur5.srdf", ignore_pair=["fts_robotside:wrist_2_link"], limit=limit,
        time_limit=seconds, out=out / f"{scenario}.csv",
    )  # fmt: skip


def _f(rows: list[dict], key: str) -> np.ndarray:
    return np.array([float(r[key]) for r in rows if r[key] != ""])


def _solved(rows: list[dict], planner: str) -> list[dict]:
    return [r for r in rows if r["planner"] == planner and r["solved"] == 1]


def targets(rows: list[dict], names: list[str]) -> str:
    """Our targets, per scenario and overall, against OMPL measured in the same run."""
    lines = [
        "| scenario | solved (ours) | within 1 s | median total ms ours / OMPL = ratio"
        " | mean length ours / OMPL = ratio | re-check failures ours / OMPL |",
        "|---|---|---|---|---|---|",
    ]
    for scenario in (*names, "all"):
        rs = [r for r in rows if scenario in ("all", r["scenario"])]
        valid = [r for r in rs if r["planner"] == OURS and r["valid"] == 1]
        ours, ompl = _solved(rs, OURS), _solved(rs, OMPL)
        t_ours, t_ompl = np.median(_f(ours, "time_s")) * 1e3, np.median(_f(ompl, "time_s")) * 1e3
        fast = sum(float(r["time_s"]) <= 1.0 for r in ours)
        bad = [sum(r["recheck_ok"] != 1 for r in x) for x in (ours, ompl)]
        lines.append(
            f"| {scenario} | {len(ours)}/{len(valid)} ({100 * len(ours) / len(valid):.1f}%) | "
            f"{fast}/{len(valid)} | {t_ours:.1f} / {t_ompl:.1f} = {t_ours / t_ompl:.2f} | "
            f"{np.mean(_f(ours, 'length')):.2f} / {np.mean(_f(ompl, 'length')):.2f} = "
            f"{np.mean(_f(ours, 'length')) / np.mean(_f(ompl, 'length')):.2f} | "
            f"{bad[0]} / {bad[1]} |"
        )
    return "\n".join(lines)


def _col(rows: list[dict], key: str) -> np.ndarray:
    """A per-row stage time (0 where the stage did not run)."""
    return np.array([float(r[key]) if r[key] != "" else 0.0 for r in rows])


def ablation(rows: list[dict], names: list[str]) -> str:
    """de-astar's stages on the same runs: cumulative median time and mean length."""
    lines = ["| scenario | stage | median cumulative ms | mean length (rad) |", "|---|---|---|---|"]
    for scenario in names:
        ours = [r for r in _solved(rows, OURS) if r["scenario"] == scenario]
        search, rrt, cut, de = (_col(ours, f"{s}_s") for s in ("search", "rrt", "shortcut", "de"))
        stalled = int(sum(r["rrt_s"] != "" for r in ours))
        stages = [
            (
                f"search raw (RRT-Connect after the lattice: {stalled})",
                search + rrt,
                _f(ours, "search_length"),
            ),
            ("+ shortcut", search + rrt + cut, _f(ours, "shortcut_length")),
            ("+ DE", search + rrt + cut + de, _f(ours, "de_length")),
            ("+ tighten (+ any re-check)", _f(ours, "time_s"), _f(ours, "length")),
        ]
        for name, t, length in stages:
            ms, rad = np.median(t) * 1e3, np.mean(length)
            lines.append(f"| {scenario} | {name} | {ms:.1f} | {rad:.3f} |")
    return "\n".join(lines)


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--limit", type=int, help="first N problems per scenario (default: all)")
    p.add_argument("--time-limit", type=float, default=5.0, help="seconds per query")
    p.add_argument("--astar-limit", type=int, default=10,
                   help="problems for classic astar (0: none)")  # fmt: skip
    p.add_argument("--out-dir", type=Path, default=Path("out/bench_mbm"))
    p.add_argument("--mbm-dir", type=Path, default=MBM, help="folder of MBM scenario files")
    a = p.parse_args()
    print(machine_line())
    print("versions:", ", ".join(f"{k} {v}" for k, v in provenance.versions().items()))
    names = scenarios(a.mbm_dir)
    rows, classic = [], []
    for scenario in names:
        args = _args(a.mbm_dir, scenario, a.out_dir, a.limit, a.time_limit)
        part = bench(args, [OURS, "improved-astar", "rrt-connect", OMPL])
        write_csv(part, args.out)
        rows += part
        if a.astar_limit <= 0:
            continue
        args = _args(a.mbm_dir, scenario, a.out_dir / "astar", a.astar_limit, 1.0)
        part = bench(args, ["astar", OURS])
        write_csv(part, args.out)
        classic += part
    print("\n" + summary(rows))
    print("\ntargets (same run, same checker):\n" + targets(rows, names))
    print("\nablation (de-astar's own stages):\n" + ablation(rows, names))
    if classic:
        print(f"\nclassic lattice A* vs de-astar, first {a.astar_limit} problems, 1 s budget:")
        print(summary(classic))
    print(f"\nCSV files in {a.out_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
