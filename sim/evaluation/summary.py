"""The table `picksim run` prints: one line per fruit, then the episode's headline metrics."""

from __future__ import annotations

from pathlib import Path


def _pct(x: float | None) -> str:
    return "n/a" if x is None else f"{100 * x:.0f}%"


def print_summary(metrics: dict, out_dir: Path) -> None:
    print(f"{'fruit':<16} {'result':<8} {'stage':<9} {'cycle s':>7}  reason")
    for f in metrics["fruit"]:
        result = "picked" if f["picked"] else ("failed" if f["reachable"] else "unreach")
        cycle = f"{f['cycle_time_s']:.1f}" if f["picked"] else "-"
        print(f"{f['name']:<16} {result:<8} {f['stage']:<9} {cycle:>7}  {f['reason']}")
    ct = metrics["cycle_time_s"]["with_base"]
    print(
        f"picked {metrics['fruits_picked']}/{metrics['fruits_total']} "
        f"(reachable {metrics['fruits_reachable']}: {_pct(metrics['success_reachable'])}), "
        f"cycle {'n/a' if ct is None else f'{ct:.1f} s'}, "
        f"{metrics['picks_per_hour']:.0f} picks/h, contacts {metrics['robot_obstacle_contacts']}, "
        f"sim {metrics['sim_time_s']:.1f} s in {metrics['wall_time_s']:.1f} s wall -> {out_dir}"
    )
