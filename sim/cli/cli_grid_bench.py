"""`picksim grid-bench`: A* variants on a Moving AI map and its scenario file, one CSV row each.

Rows: query,variant,expanded,generated,cost,optimal,time_ms,status,bucket (`optimal` is the
.scen's length). The summary gives, per variant, the share of queries solved at the .scen's
optimal length (to its printed precision, relative 1e-5), total expansions relative to classic
(classic is run for the ratio even when not asked for) and the median wall time per query.
"""

from __future__ import annotations

import argparse
import csv
import statistics
from pathlib import Path

from picksim.planner.formats.movingai import MovingAIFormatError, Query, read_map, read_scen
from picksim.planner.grid.astar import VARIANTS, GridSearcher, Variant, get_variant
from picksim.planner.grid.result import GridResult
from picksim.sim.errors import InputError

COLUMNS = ("query", "variant", "expanded", "generated", "cost", "optimal", "time_ms", "status",
           "bucket")  # fmt: skip
OPTIMAL_RTOL = 1e-5


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "grid-bench",
        help="run grid A* variants on a Moving AI .map/.scen pair",
        description=__doc__.splitlines()[0],
    )
    p.add_argument("--map", required=True, type=Path, help="Moving AI .map file")
    p.add_argument("--scen", required=True, type=Path, help="its .scen file")
    names = ", ".join(VARIANTS)
    p.add_argument("--variant", action="append", metavar="NAME",
                   help=f"repeatable; NAME[:key=value,...]; default: all of {names}")  # fmt: skip
    p.add_argument("--out", required=True, type=Path, help="CSV file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        blocked = read_map(args.map)
        queries = read_scen(args.scen)
    except MovingAIFormatError as exc:
        raise InputError(str(exc)) from None
    if not queries:
        raise InputError(f"{args.scen}: no queries")
    if queries[0].map_shape != blocked.shape:
        raise InputError(f"{args.scen} is for a {_size(queries[0].map_shape)} map, "
                         f"{args.map} is {_size(blocked.shape)}")  # fmt: skip
    variants = _variants(args.variant or list(VARIANTS))
    searcher = GridSearcher(blocked, 8)
    searcher.search(queries[0].start, queries[0].start, "classic")  # compile or load the engine
    results = {v.label: [searcher.search(q.start, q.goal, v) for q in queries] for v in variants}
    if "classic" not in results:
        results["classic"] = [searcher.search(q.start, q.goal, "classic") for q in queries]
    labels = [v.label for v in variants]
    _write(args.out, queries, {k: results[k] for k in labels})
    print(f"grid-bench: {args.map.name} {_size(blocked.shape)}, {len(queries)} queries "
          f"-> {args.out}")  # fmt: skip
    print(f"{'variant':24s} {'solved':>8s} {'optimal':>8s} {'expanded/classic':>17s} "
          f"{'median ms':>10s}")  # fmt: skip
    classic = sum(r.expanded for r in results["classic"])
    for label in labels:
        rs = results[label]
        solved = sum(r.solved for r in rs)
        optimal = sum(_is_optimal(r, q) for r, q in zip(rs, queries, strict=True))
        ratio = sum(r.expanded for r in rs) / classic if classic else float("nan")
        median = statistics.median(r.seconds for r in rs) * 1e3
        print(f"{label:24s} {solved:>8d} {optimal / len(rs):>8.1%} {ratio:>17.3f} "
              f"{median:>10.3f}")  # fmt: skip
    return 0


def _variants(specs: list[str]) -> list[Variant]:
    out: dict[str, Variant] = {}
    for spec in specs:
        try:
            v = get_variant(spec)
        except ValueError as exc:
            raise InputError(f"--variant {spec}: {exc}") from None
        out.setdefault(v.label, v)
    return list(out.values())


def _is_optimal(r: GridResult, q: Query) -> bool:
    return r.solved and abs(r.cost - q.optimal) <= OPTIMAL_RTOL * max(1.0, q.optimal)


def _write(path: Path, queries: list[Query], results: dict[str, list[GridResult]]) -> None:
    try:
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(COLUMNS)
            for label, rs in results.items():
                for q, r in zip(queries, rs, strict=True):
                    cost = f"{r.cost:.6f}" if r.solved else ""
                    w.writerow([q.index, label, r.expanded, r.generated, cost, q.optimal,
                                f"{r.seconds * 1e3:.4f}", r.status.value, q.bucket])  # fmt: skip
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None


def _size(shape: tuple[int, ...]) -> str:
    return "x".join(map(str, shape[::-1]))  # width x height, as Moving AI writes it
