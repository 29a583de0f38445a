"""Grid A* benchmark: every variant against classic A*, and speed against pyastar2d and scipy.

    .venv/bin/python scripts/bench_grid.py [--seed 0] [--repeats 3] [--quick]

Maps: seeded random 2D grids (64^2, 256^2, 1024^2; obstacle density 10-35%), queries between
random cells of the largest connected component, plus the Moving AI arena map with its 160
queries (read from ../shared/benchmarks/movingai). Times are process CPU seconds, best of
`--repeats` per query, baseline and ours interleaved query by query (on a shared machine wall
time mostly measures the neighbours), the first query of each map run once untimed first.
Ratios > 1 mean ours is faster: against pyastar2d, the median over the queries of the per-query
time ratio, and the ratio of the total times (throughput on the query mix). The first line names
the machine and the versions.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import itertools
import platform
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np
import pyastar2d
import scipy.sparse as sp
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

from picksim.planner.formats.movingai import read_map, read_scen
from picksim.planner.grid.astar import VARIANTS, GridSearcher
from picksim.sim.provenance import host

ARENA = Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "movingai" / "arena.map"
Query = tuple[tuple[int, ...], tuple[int, ...]]


def machine() -> str:
    """One line naming the machine and the versions that matter for these numbers."""
    h = host()
    names = ("numpy", "scipy", "numba", "pyastar2d")
    versions = ", ".join(
        [f"python {platform.python_version()}"]
        + [f"{n} {importlib.metadata.version(n)}" for n in names]
    )
    return f"{h['platform']}; {h['cpu']}; {h['cores']} cores; {versions}"


def random_map(rng: np.random.Generator, n: int, density: float) -> np.ndarray:
    return rng.random((n, n)) < density


def component_queries(rng: np.random.Generator, blocked: np.ndarray, k: int) -> list[Query]:
    """k (start, goal) pairs in the largest 4-connected free component (the same components as
    8-connected without corner cutting), so every query has a path."""
    labels, _ = ndimage.label(~blocked)
    largest = np.bincount(labels.ravel())[1:].argmax() + 1
    cells = np.argwhere(labels == largest)
    picks = rng.integers(0, len(cells), (k, 2))
    return [(tuple(map(int, cells[i])), tuple(map(int, cells[j]))) for i, j in picks]


def best(fn: Callable[[], object], repeats: int) -> tuple[float, object]:
    """(lowest process time over `repeats` calls, the last result)."""
    times = []
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        times.append(time.process_time() - t0)
    return min(times), out


def grid_graph(blocked: np.ndarray, connectivity: int) -> sp.csr_matrix:
    """The 2D grid as a scipy graph (no cut corners), for the Dijkstra baseline."""
    h, w = blocked.shape
    index = np.arange(blocked.size).reshape(h, w)
    free = ~blocked
    parts = []
    for di, dj in itertools.product((-1, 0, 1), repeat=2):
        if (di, dj) == (0, 0) or (connectivity == 4 and di and dj):
            continue
        a = (slice(max(0, -di), h - max(0, di)), slice(max(0, -dj), w - max(0, dj)))
        b = (slice(max(0, di), h - max(0, -di)), slice(max(0, dj), w - max(0, -dj)))
        ok = free[a] & free[b]
        if di and dj:
            ok &= free[b[0], a[1]] & free[a[0], b[1]]
        parts.append((index[a][ok], index[b][ok], np.full(ok.sum(), np.hypot(di, dj))))
    rows, cols, costs = (np.concatenate(x) for x in zip(*parts, strict=True))
    return sp.csr_matrix((costs, (rows, cols)), shape=(blocked.size, blocked.size))


def map_sets(seed: int, quick: bool) -> list[tuple[str, list[tuple[np.ndarray, list[Query]]]]]:
    """(label, [(map, queries)]) for each size, each derived from its own seeded Generator."""
    sets = []
    plan = [(64, (0.10, 0.20, 0.30, 0.35), 2, 12), (256, (0.10, 0.20, 0.30, 0.35), 1, 8),
            (1024, (0.10, 0.25, 0.35), 1, 3 if quick else 6)]  # fmt: skip
    for n, densities, maps, k in plan:
        rng = np.random.default_rng([seed, n])
        items = []
        for d in densities:
            for _ in range(maps):
                blocked = random_map(rng, n, d)
                items.append((blocked, component_queries(rng, blocked, k)))
        sets.append((f"random {n}^2", items))
    if ARENA.exists():
        arena = read_map(ARENA)
        qs = [(q.start, q.goal) for q in read_scen(f"{ARENA}.scen")]
        sets.append(("arena 49^2 (160)", [(arena, qs)]))
    return sets


def variant_rows(sets, repeats: int) -> list[list[str]]:
    """Per map set and variant: expansions, extra cost and time, each relative to classic."""
    rows = []
    for label, items in sets:
        stats = {v: {"exp": 0, "time": 0.0, "extra": []} for v in VARIANTS}
        for blocked, queries in items:
            searcher = GridSearcher(blocked, 8)
            for start, goal in queries:
                base = None
                for name in VARIANTS:
                    t, r = best(partial(searcher.search, start, goal, name), repeats)
                    base = base or r
                    s = stats[name]
                    s["exp"] += r.expanded
                    s["time"] += t
                    extra = 100.0 * (r.cost / base.cost - 1) if base.cost else 0.0
                    s["extra"].append(extra if abs(extra) > 1e-9 else 0.0)  # round-off: 0
        c = stats["classic"]
        for name, s in stats.items():
            rows.append([label, name, f"{s['exp'] / c['exp']:.3f}",
                         f"{np.mean(s['extra']):.2f}", f"{np.max(s['extra']):.2f}",
                         f"{c['time'] / s['time']:.2f}"])  # fmt: skip
    return rows


GRAPHS = {
    4: "4-conn (the same graph)",
    "unit": "8-conn pyastar2d's graph",
    "movingai": "8-conn Moving AI graph",
}


def speed_rows(sets, repeats: int) -> tuple[list[list[str]], list[list[str]]]:
    """Per random-map size and connectivity, on the same queries: median ms/query and median
    expansions of pyastar2d and ours, and x = pyastar2d time / ours (median of the per-query
    ratios, and of the total times). Plus scipy's Dijkstra against our fastest optimal variant.

    pyastar2d's 8-connected graph is not the product's: its diagonals cost 1 and may cut corners
    (Chebyshev h). Ours runs on that graph (`unit_diagonals`) and on the Moving AI graph (sqrt(2)
    diagonals, no corner cutting: a different, harder problem on the same queries), where x still
    compares with pyastar2d on its own graph. Every query's cost on the shared graph is checked
    equal to pyastar2d's path length. The first query of each map runs once untimed (warm-up).
    """
    rows, dij_rows = [], []
    for label, items in sets:
        if not label.startswith("random"):
            continue
        for conn in (4, 8):
            runs = {"same": (conn == 8, "octile")}
            if conn == 8:
                runs |= {"octile": (False, "octile"), "pruned": (False, "pruned")}
            times: dict[str, list[float]] = {k: [] for k in ["pyastar2d", *runs]}
            expanded: dict[str, list[int]] = {k: [] for k in runs}
            dij = dij_ours = 0.0
            for blocked, queries in items:
                weights = np.where(blocked, np.inf, 1.0).astype(np.float32)
                searchers = {k: GridSearcher(blocked, conn, unit) for k, (unit, _) in runs.items()}
                pyastar2d.astar_path(weights, *queries[0], conn == 8)  # warm-up, untimed
                for k, (_, name) in runs.items():
                    searchers[k].search(*queries[0], name)
                for start, goal in queries:
                    pya = partial(pyastar2d.astar_path, weights, start, goal, conn == 8)
                    t, path = best(pya, repeats)
                    times["pyastar2d"].append(t)
                    for k, (_, name) in runs.items():
                        t, r = best(partial(searchers[k].search, start, goal, name), repeats)
                        times[k].append(t)
                        expanded[k].append(r.expanded)
                        if k == "same" and r.cost != len(path) - 1:
                            raise AssertionError(f"not the same graph: {r.cost} vs {len(path) - 1}")
                fast, fast_name = ("pruned", "pruned") if conn == 8 else ("same", "octile")
                start, goal = queries[0]
                graph = grid_graph(blocked, conn)
                src = int(np.ravel_multi_index(start, blocked.shape))
                dij += best(partial(dijkstra, graph, indices=src), 1)[0]
                dij_ours += best(partial(searchers[fast].search, start, goal, fast_name), repeats)[
                    0
                ]
            py = np.array(times["pyastar2d"])
            n = len(py)
            rows.append([label, GRAPHS[conn if conn == 4 else "unit"], "pyastar2d", str(n),
                         f"{1e3 * np.median(py):.3f}", "-", "1.00x", "1.00x"])  # fmt: skip
            for k, (unit, name) in runs.items():
                ours = np.array(times[k])
                graph_name = GRAPHS[4 if conn == 4 else ("unit" if unit else "movingai")]
                engine = f"ours {name}" + (" (JPS)" if name == "pruned" else "")
                rows.append([label, graph_name, engine, str(n), f"{1e3 * np.median(ours):.3f}",
                             f"{np.median(expanded[k]):.0f}", f"{np.median(py / ours):.2f}x",
                             f"{py.sum() / ours.sum():.2f}x"])  # fmt: skip
            m = len(items)
            dij_rows.append([f"{label} {conn}-conn", str(m), f"{1e3 * dij / m:.1f}",
                             fast_name, f"{1e3 * dij_ours / m:.3f}",
                             f"{dij / dij_ours:.0f}x"])  # fmt: skip
    return rows, dij_rows


def print_table(headers: list[str], rows: list[list[str]]) -> None:
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(headers)]
    print("  ".join(h.ljust(w) for h, w in zip(headers, widths, strict=True)))
    for r in rows:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true", help="fewer 1024^2 queries")
    args = parser.parse_args()
    wall = time.perf_counter()
    GridSearcher(np.zeros((2, 2), bool)).search((0, 0), (1, 1), "classic")  # load the engine
    sets = map_sets(args.seed, args.quick)
    print(f"machine: {machine()}")
    print(f"seed {args.seed}, best of {args.repeats} process-CPU timings per query\n")
    print("Variants vs classic A* (8-connected, diagonal sqrt(2), no corner cutting):")
    print_table(["maps", "variant", "expanded/classic", "extra cost % mean", "max",
                 "speed vs classic"], variant_rows(sets, args.repeats))  # fmt: skip
    rows, dij_rows = speed_rows(sets, args.repeats)
    print(
        "\nSpeed vs pyastar2d on the same queries (x > 1: ours faster; process CPU time, best of "
        f"{args.repeats} per query):"
    )
    print_table(["maps", "graph", "engine", "queries", "median ms", "median expanded",
                 "x median", "x total"], rows)  # fmt: skip
    print("\nx median: the median over queries of pyastar2d's time / ours; x total: the ratio of "
          "the summed times\n(throughput on this query mix). pyastar2d's 8-connected graph: "
          "diagonals cost 1 and may cut corners\n(Chebyshev h); the Moving AI graph: sqrt(2) "
          "diagonals, no corner cutting; its x is against pyastar2d on\npyastar2d's own graph "
          "(the problems differ, the queries are the same).")  # fmt: skip
    print(
        "\nscipy Dijkstra (single source to every cell, no early exit) vs our fastest optimal "
        "variant, first query of each map:"
    )
    print_table(["maps", "n maps", "dijkstra ms", "ours", "ours ms", "x"], dij_rows)
    print(f"\ntotal wall time {time.perf_counter() - wall:.0f} s")


if __name__ == "__main__":
    main()
