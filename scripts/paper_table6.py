"""The paper's Table 6/8 experiment: visited nodes and time, traditional vs improved A*.

    .venv/bin/python scripts/paper_table6.py [--seed 0] [--repeats 5]

Ten seeded grid maps (20^2 to 50^2, 20-30% random obstacles, start and goal in opposite corners,
8-connected, diagonal sqrt(2), no corner cutting). "Traditional" is classic A* (Euclidean h);
"improved" is the paper's angle-cosine term at omega = 5 and 12, read literally (see
grid.astar.variants); beside them the product's own improvements: the tight octile h, weighted
A* (w2 = 1.5) and jump-point pruning. Visited nodes = expanded nodes; times are process CPU
milliseconds, best of `--repeats`. The paper prints per-map values we do not have: only its
ranges (traditional 60-871 nodes, 1.9-10.6 ms) and its claim (about 40% fewer visited nodes) are
set beside ours.
"""

from __future__ import annotations

import argparse
from functools import partial

import numpy as np
from bench_grid import best, machine, print_table
from scipy import ndimage

from picksim.planner.grid.astar import GridSearcher

PAPER = {"nodes": (60, 871), "ms": (1.9, 10.6), "reduction": 40.0}
VARIANTS = {
    "traditional": "classic",
    "omega=5": "angle-cosine:omega=5",
    "omega=12": "angle-cosine:omega=12",
    "octile": "octile",
    "weighted": "weighted",
    "pruned": "pruned",
}
SIZES = (20, 20, 25, 25, 30, 30, 40, 40, 50, 50)


def paper_map(rng: np.random.Generator, n: int) -> np.ndarray:
    """A random n x n map whose opposite corners are free and connected (redrawn until so)."""
    density = rng.uniform(0.2, 0.3)
    while True:
        blocked = rng.random((n, n)) < density
        blocked[:2, :2] = blocked[-2:, -2:] = False
        labels, _ = ndimage.label(~blocked)
        if labels[0, 0] == labels[-1, -1]:
            return blocked


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    GridSearcher(np.zeros((2, 2), bool)).search((0, 0), (1, 1), "classic")  # load the engine
    rng = np.random.default_rng(args.seed)
    rows, nodes, times, costs = [], {k: [] for k in VARIANTS}, {k: [] for k in VARIANTS}, {}
    for i, n in enumerate(SIZES):
        blocked = paper_map(rng, n)
        searcher = GridSearcher(blocked, 8)
        row = [str(i + 1), f"{n}x{n}", f"{blocked.mean():.0%}"]
        for key, spec in VARIANTS.items():
            t, r = best(partial(searcher.search, (0, 0), (n - 1, n - 1), spec), args.repeats)
            nodes[key].append(r.expanded)
            times[key].append(1e3 * t)
            costs.setdefault(key, []).append(r.cost)
            row += [str(r.expanded), f"{1e3 * t:.3f}"]
        rows.append(row)
    print(f"machine: {machine()}")
    print(f"seed {args.seed}, best of {args.repeats} process-CPU timings\n")
    headers = ["map", "size", "blocked"]
    for key in VARIANTS:
        headers += [f"{key} nodes", "ms"]
    print_table(headers, rows)
    print()
    summary = []
    base = np.array(nodes["traditional"], dtype=float)
    for key in VARIANTS:
        change = 100.0 * (np.array(nodes[key]) / base - 1.0)
        extra = 100.0 * (np.array(costs[key]) / np.array(costs["traditional"]) - 1.0)
        summary.append([key, f"{min(nodes[key])}-{max(nodes[key])}",
                        f"{min(times[key]):.3f}-{max(times[key]):.3f}", f"{change.mean():+.1f}",
                        f"{extra.mean():.2f}", f"{extra.max():.2f}"])  # fmt: skip
    summary.append(["paper: traditional", f"{PAPER['nodes'][0]}-{PAPER['nodes'][1]}",
                    f"{PAPER['ms'][0]}-{PAPER['ms'][1]}", "", "", ""])  # fmt: skip
    summary.append(["paper: improved", "", "", f"about -{PAPER['reduction']:.0f}", "", ""])
    print_table(["variant", "visited nodes", "ms", "nodes vs traditional %",
                 "path cost +% mean", "max"], summary)  # fmt: skip
    print()
    print(verdict(nodes, times))


def verdict(nodes: dict[str, list[int]], times: dict[str, list[float]]) -> str:
    """The sentence on what reproduces, written from the numbers just measured."""
    base = np.array(nodes["traditional"], dtype=float)
    change = {k: 100.0 * np.mean(np.array(v) / base - 1.0) for k, v in nodes.items()}
    lo, hi = min(nodes["traditional"]), max(nodes["traditional"])
    t_lo, t_hi = min(times["traditional"]), max(times["traditional"])
    angle = " and ".join(f"{change[k]:+.0f}% ({k})" for k in ("omega=5", "omega=12"))
    reproduced = all(change[k] <= -0.5 * PAPER["reduction"] for k in ("omega=5", "omega=12"))
    if reproduced:
        claim = f"Reproduces: the angle-cosine term changes visited nodes by {angle}"
    else:
        claim = (
            "Does not reproduce: the paper's angle-cosine term, read literally, changes "
            f"visited nodes by {angle}"
        )
    return (
        f"Reproduces in scale: traditional A* visits {lo}-{hi} nodes on these maps (the paper: "
        f"60-871 on its own, unpublished maps), in {t_lo:.2f}-{t_hi:.2f} ms rather than "
        f"1.9-10.6 ms (compiled code, another machine). {claim}, against about -40%. "
        f"Reductions of that size come here from other means: octile h {change['octile']:+.0f}% "
        f"(same optimal paths), weighted A* {change['weighted']:+.0f}% (longer paths, within "
        f"1.5x), jump-point pruning {change['pruned']:+.0f}% (optimal; it counts jump points, "
        "not the cells its scans pass over)."
    )


if __name__ == "__main__":
    main()
