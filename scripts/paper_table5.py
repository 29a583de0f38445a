"""The paper's Table 5 experiment: length, overall cost and time of 3D terrain paths, A* vs DE + A*.

    .venv/bin/python scripts/paper_table5.py [--seed 0] [--repeats 3] [--resolution 0.25]

Two seeded terrains (`mountain`: Gaussian hills; `urban`: box buildings), voxelised by
`grid.occupancy.voxel_grid` (up to 1 m above the highest point). Start: the ground voxel of column
(0, 0); goal: 1 m above the ground of the far corner column (`terrain.terrain_path`). Rows:
improved A* (the product's `pruned` variant, 26-connected, no corner cutting); shortcut only
(greedy line-of-sight shortcutting of that path on the voxel grid); DE + improved A* (DE/best/1/bin
over the shortcut path's interior waypoints in continuous 3D); and, for reference, DE over the
A* path's corner points without shortcutting. Line of sight and DE's collision term use an exact
3D DDA on the voxels (touching a blocked voxel is a collision); every path is then re-checked by
that test and by dense point sampling (a quarter voxel). Overall cost f = w1 * Gamma + w2 * sigma,
Gamma the length in voxels, sigma the sum of turning angles (rad); w1 = 1, w2 = 5 are ours (see
`terrain.terrain_path`). Times are process-CPU ms, best of `--repeats`, each row the sum of its
stages (A* search on a prepared searcher, shortcut, DE). The paper gives one pair of numbers for
its terrain study, which is set beside both terrains.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from bench_grid import machine, print_table

from picksim.planner.grid.astar import GridSearcher
from picksim.planner.terrain.terrain_path import (
    W1,
    W2,
    TerrainDEOptions,
    cells_to_path,
    corner_points,
    de_refine_path,
    path_cost,
    path_free,
    path_length,
    sampled_free,
    shortcut_path,
    terrain_problem,
    turning_angles,
)
from picksim.scenes.generators import generate

PAPER = {"A*": (197.67, 247.39), "DE": (156.52, 201.44)}  # (length, overall cost)
TERRAINS = ("mountain", "urban")
CLEARANCE = 1.0  # m above the ground at the goal
ROWS = ("improved A*", "shortcut only", "DE + improved A*", "DE on A* corners (no shortcut)")


def timed(fn: Callable[[], Any], repeats: int) -> tuple[float, Any]:
    """(lowest process-CPU ms over `repeats` calls, the last result)."""
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return 1e3 * best, out


def run_terrain(name: str, index: int, args: argparse.Namespace) -> list[dict[str, Any]]:
    """The four rows for one terrain: each a dict of path, stage times and counts."""
    grid, start, goal = terrain_problem(generate(name, args.seed), args.resolution, CLEARANCE)
    searcher = GridSearcher(grid.blocked)
    searcher.search(start, goal, "pruned")  # builds the pruning table once, outside the timing
    t_astar, result = timed(lambda: searcher.search(start, goal, "pruned"), args.repeats)
    if not result.solved:
        raise SystemExit(f"{name}: A* found no path ({result.reason})")
    astar = cells_to_path(grid, result.path)
    t_short, short = timed(lambda: shortcut_path(grid, astar), args.repeats)
    opts = TerrainDEOptions()

    def refine(path: np.ndarray, row: int):
        rng = np.random.default_rng([args.seed, index, row])  # fresh and equal on every repeat
        return de_refine_path(grid, path, rng, opts)

    t_de, de = timed(lambda: refine(short, 2), args.repeats)
    corners = corner_points(astar)
    t_de2, de2 = timed(lambda: refine(corners, 3), args.repeats)
    rows = [
        (astar, t_astar, 0, True),
        (short, t_astar + t_short, 0, True),
        (de.path, t_astar + t_short + t_de, de.evaluations, de.accepted),
        (de2.path, t_astar + t_de2, de2.evaluations, de2.accepted),
    ]
    out = []
    for label, (path, ms, evals, accepted) in zip(ROWS, rows, strict=True):
        out.append({
            "terrain": name, "method": label, "path": path, "ms": ms, "evals": evals,
            "accepted": accepted, "expanded": result.expanded,
            "length": path_length(path) / grid.resolution,
            "sigma": float(turning_angles(path).sum()),
            "cost": path_cost(path, W1, W2, grid.resolution),
            "free": path_free(grid, path) and sampled_free(grid, path),
            "straight": float(np.linalg.norm(path[-1] - path[0])) / grid.resolution,
            "grid": grid,
        })  # fmt: skip
    return out


def axis_only(name: str, index: int, args: argparse.Namespace) -> tuple[float, float, float]:
    """Length of a 6-connected (axis moves only) octile A* path, and after shortcut + DE."""
    grid, start, goal = terrain_problem(generate(name, args.seed), args.resolution, CLEARANCE)
    result = GridSearcher(grid.blocked, 6).search(start, goal, "octile")
    path = cells_to_path(grid, result.path)
    rng = np.random.default_rng([args.seed, index, 9])
    de = de_refine_path(grid, shortcut_path(grid, path), rng).path
    assert path_free(grid, de) and sampled_free(grid, de)
    length = path_length(path) / grid.resolution
    return length, path_length(de) / grid.resolution, path_cost(path, W1, W2, grid.resolution)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="scene and DE seed")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--resolution", type=float, default=0.25, help="voxel size (m)")
    args = parser.parse_args()
    results = [run_terrain(name, i, args) for i, name in enumerate(TERRAINS)]
    opts = TerrainDEOptions()
    print(f"machine: {machine()}")
    print(f"seed {args.seed}; voxels {args.resolution} m; goal {CLEARANCE} m above the ground; "
          f"f = w1 * length + w2 * sum of turning angles, w1 = {W1:g} /voxel, w2 = {W2:g} "
          f"voxel/rad; DE population {opts.population}, {opts.generations} generations, box "
          f"+-{opts.spread:g} voxels; best of {args.repeats} process-CPU timings\n")  # fmt: skip
    rows = []
    for terrain in results:
        shape = "x".join(map(str, terrain[0]["grid"].shape))
        for r in terrain:
            rows.append([f"{r['terrain']} ({shape})", r["method"], f"{r['length']:.2f}",
                         f"{r['length'] * args.resolution:.2f}", f"{r['sigma']:.2f}",
                         f"{r['cost']:.2f}", f"{r['ms']:.2f}", str(r["expanded"]),
                         str(r["evals"]) if r["evals"] else "",
                         "yes" if r["free"] else "NO"])  # fmt: skip
    for key, label in (("A*", "improved A*"), ("DE", "DE + improved A*")):
        length, cost = PAPER[key]
        rows.append(["paper", label, f"{length:.2f}", "", "", f"{cost:.2f}", "", "", "", ""])
    print_table(["terrain (voxels)", "method", "length (voxels)", "length (m)", "turning (rad)",
                 "overall cost f", "time (ms)", "nodes expanded", "DE evaluations",
                 "collision-free"], rows)  # fmt: skip
    print()
    axis = [axis_only(name, i, args) for i, name in enumerate(TERRAINS)]
    for name, (a, d, _) in zip(TERRAINS, axis, strict=True):
        print(
            f"sensitivity, 6-connected A* ({name}): length {a:.2f} -> {d:.2f} voxels after "
            f"shortcut + DE ({100 * (1 - d / a):.1f}% shorter)"
        )
    print()
    print(verdict(results, axis))


def _drop(before: float, after: float) -> float:
    return 100.0 * (1.0 - after / before)


def verdict(results: list[list[dict[str, Any]]], axis: list[tuple[float, float, float]]) -> str:
    """The sentences on what reproduces, written from the numbers just measured."""
    p_len = _drop(PAPER["A*"][0], PAPER["DE"][0])
    p_cost = _drop(PAPER["A*"][1], PAPER["DE"][1])
    parts, shares = [], []
    all_free = all(r["free"] for terrain in results for r in terrain)
    never_worse = True
    for terrain in results:
        a, s, d = terrain[0], terrain[1], terrain[2]
        parts.append(f"{a['terrain']} {_drop(a['length'], d['length']):.1f}% length and "
                     f"{_drop(a['cost'], d['cost']):.1f}% cost")  # fmt: skip
        shares.append(100.0 * (a["length"] - s["length"]) / max(a["length"] - d["length"], 1e-12))
        never_worse &= d["length"] <= s["length"] + 1e-9 and d["cost"] <= s["cost"] + 1e-9
    dl = [_drop(t[0]["length"], t[2]["length"]) for t in results]
    dc = [_drop(t[0]["cost"], t[2]["cost"]) for t in results]
    detour = [100.0 * (t[0]["length"] / t[0]["straight"] - 1.0) for t in results]
    smooth = [(t[0]["cost"] - t[0]["length"], t[2]["cost"] - t[2]["length"]) for t in results]
    smooth_text = ", ".join(f"{a:.1f} -> {d:.1f}" for a, d in smooth)
    axis_text = ", ".join(
        f"{_drop(a, d):.1f}% ({name})" for name, (a, d, _) in zip(TERRAINS, axis, strict=True)
    )
    sign = "reduces both" if min(dl) > 0 and min(dc) > 0 else "does not reduce both"
    return (
        f"Reproduces in direction: DE + improved A* {sign} length and overall cost against "
        f"improved A* alone ({'; '.join(parts)}; paper {p_len:.1f}% and {p_cost:.1f}%), never "
        f"returns a path longer or costlier than its input, and every path is "
        f"{'collision-free by both checks' if all_free else 'NOT collision-free'}"
        f"{'' if never_worse else ' (but DE was worse than its input somewhere)'}. "
        f"Does not reproduce in size: the length gain is {min(dl):.1f}-{max(dl):.1f}%, not "
        f"{p_len:.1f}%, because the 26-connected A* path is only "
        f"{min(detour):.1f}-{max(detour):.1f}% longer than the straight start-goal segment "
        f"here, and the line-of-sight shortcut alone gives {min(shares):.0f}-{max(shares):.0f}% "
        f"of DE's length gain. The cost gain ({min(dc):.1f}-{max(dc):.1f}% against "
        f"{p_cost:.1f}%) is not comparable: it depends on our smoothness term and w2, and the "
        f"A* staircase's turns dominate it; w2 * sigma goes {smooth_text} voxels here, while "
        f"the paper's cost minus length barely changes (49.7 -> 44.9). With axis-only "
        f"(6-connected) A* the same pipeline shortens the path by {axis_text}, nearer the "
        f"paper's figure, which suggests (we cannot tell from the paper) that its A* moved "
        f"along fewer directions than ours."
    )


if __name__ == "__main__":
    main()
