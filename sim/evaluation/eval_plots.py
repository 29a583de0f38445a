"""The evaluation's matplotlib figures (Agg backend, no display needed), written atomically.

- `success.png`        success over reachable fruit per planner and scene, 95% Wilson bars;
- `planning_time.png`  distribution of planning seconds per episode, per planner;
- `path_length.png`    distribution of the executed arm path per picked fruit, per planner;
- `sway.png`           success against sway amplitude, when more than one amplitude ran.
"""

from __future__ import annotations

import io
from pathlib import Path

from picksim.sim.evaluation.eval_stats import planning_total, summarise
from picksim.sim.outputs import atomic_write


def _save(fig, path: Path) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    atomic_write(path, buf.getvalue())
    return path.name


def _by_planner(rows: list[dict], value) -> tuple[list[str], list[list[float]]]:
    planners = sorted({r["planner"] for r in rows})
    data = []
    for p in planners:
        vals = [value(r) for r in rows if r["planner"] == p and r["status"] == "ok"]
        data.append([v for v in vals if v is not None])
    return planners, data


def _per_pick(row: dict) -> float | None:
    return row["path_length_joint_rad"] / row["fruits_picked"] if row["fruits_picked"] else None


def write_plots(rows: list[dict], out_dir: Path) -> list[str]:
    """Write the figures that the rows support; return their file names."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = []
    groups = [g for g in summarise(rows) if g.reachable]
    if groups:
        fig, ax = plt.subplots(figsize=(max(4.0, 1.2 * len(groups)), 3.2))
        x = np.arange(len(groups))
        y = np.array([g.success_reachable for g in groups])
        lo = np.array([g.success_reachable_ci[0] for g in groups])
        hi = np.array([g.success_reachable_ci[1] for g in groups])
        # a Wilson bound can sit 1e-16 inside the rate it brackets: clip the bars at zero
        err = np.clip(np.stack([y - lo, hi - y]), 0.0, None)
        ax.bar(x, 100 * y, yerr=100 * err, capsize=4, color="tab:green")
        ax.set_xticks(x, [f"{g.planner}\n{g.scene} {g.sway:g} m" for g in groups], fontsize=8)
        ax.set_ylabel("success over reachable (%)")
        ax.set_ylim(0, 105)
        names.append(_save(fig, out_dir / "success.png"))
        plt.close(fig)
    plots = [
        ("planning_time.png", planning_total, "planning time per episode (s)"),
        (
            "path_length.png",
            lambda r: (
                r["path_length_joint_rad"] / r["fruits_picked"] if r["fruits_picked"] else None
            ),
            "arm path per picked fruit (rad)",
        ),
    ]
    for fname, value, label in plots:
        planners, data = _by_planner(rows, value)
        if not any(data):
            continue
        fig, ax = plt.subplots(figsize=(max(4.0, 1.5 * len(planners)), 3.2))
        ax.boxplot([d if d else [np.nan] for d in data], tick_labels=planners)
        ax.set_ylabel(label)
        names.append(_save(fig, out_dir / fname))
        plt.close(fig)
    sways = sorted({r["sway"] for r in rows})
    if len(sways) > 1 and groups:
        fig, ax = plt.subplots(figsize=(4.5, 3.2))
        for key in sorted({(g.planner, g.scene) for g in groups}):
            gs = sorted((g for g in groups if (g.planner, g.scene) == key), key=lambda g: g.sway)
            ax.errorbar(
                [g.sway for g in gs],
                [100 * g.success_reachable for g in gs],
                yerr=[
                    [max(0.0, 100 * (g.success_reachable - g.success_reachable_ci[0])) for g in gs],
                    [max(0.0, 100 * (g.success_reachable_ci[1] - g.success_reachable)) for g in gs],
                ],
                marker="o",
                capsize=3,
                label=f"{key[0]} / {key[1]}",
            )
        ax.set_xlabel("sway amplitude (m)")
        ax.set_ylabel("success over reachable (%)")
        ax.set_ylim(0, 105)
        ax.legend(fontsize=7)
        names.append(_save(fig, out_dir / "sway.png"))
        plt.close(fig)
    return names
