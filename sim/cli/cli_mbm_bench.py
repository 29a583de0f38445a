"""`picksim mbm-bench`: run arm planners on MotionBenchMaker problems, one CSV row per pair.

Columns: scenario, index, planner, valid (start and goal collision-free under this checker),
solved, status, time_s (wall time of the whole `plan` call, refinement included), length (sum of
joint-space L2 segment lengths), recheck_ok (the returned path passes a 0.005 rad re-check),
ends_ok (it starts and ends exactly at start and goal), per-stage seconds and lengths, expanded,
configs_checked, reason. Each planner answers one untimed warm-up query first (JIT compilation).
The summary follows the reference table of ../shared/benchmarks/README.md, one row per planner:
"plan" is the search stage, "refine" the rest (shortcut + DE, or OMPL's simplifyMax).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from pathlib import Path

import numpy as np

from picksim.planner.arm.path import path_length, path_valid
from picksim.planner.arm.problem import Budget, PlanProblem, PlanResult
from picksim.planner.collision.sphere_checker import SphereChecker
from picksim.planner.formats.mbm import load_scenario
from picksim.planner.registry import PLANNERS, make_planner, planner_error
from picksim.sim import provenance
from picksim.sim.errors import InputError

RECHECK_RAD = 0.005
STAGES = ("search", "rrt", "shortcut", "de", "recheck", "tighten")
COLUMNS = (
    ["scenario", "index", "planner", "valid", "solved", "status", "time_s", "length"]
    + ["recheck_ok", "ends_ok"]
    + [f"{s}_s" for s in STAGES]
    + [f"{s}_length" for s in STAGES]
    + ["expanded", "configs_checked", "reason"]
)
SUMMARY_COLUMNS = (
    "scenario", "planner", "solved", "within 1 s", "median plan ms", "p95 ms",
    "median refine ms", "median total ms", "length raw → refined",
    "paths failing a 0.005 rad re-check",
)  # fmt: skip


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("mbm-bench", help="benchmark arm planners on MotionBenchMaker problems")
    p.add_argument("--problems", type=Path, required=True, help="MBM scenario .json")
    p.add_argument("--urdf", type=Path, required=True, help="robot URDF with sphere collisions")
    p.add_argument("--srdf", type=Path, required=True, help="SRDF with disabled collision pairs")
    p.add_argument("--ignore-pair", action="append", default=[], metavar="A:B",
                   help="another link pair to ignore (repeatable)")  # fmt: skip
    known = ", ".join(PLANNERS)  # built-ins: naming plugins here would read metadata at start-up
    p.add_argument("--planner", action="append", metavar="NAME",
                   help=f"planner (repeatable; default de-astar; built-in: {known}; "
                        "plugins: see picksim planners)")  # fmt: skip
    p.add_argument("--limit", type=int, help="only the first N problems")
    p.add_argument("--time-limit", type=float, default=5.0, help="seconds per query (default 5)")
    p.add_argument("--out", type=Path, required=True, help="results .csv to write")
    p.set_defaults(func=run)


def _pairs(raw: list[str]) -> list[tuple[str, str]]:
    out = []
    for item in raw:
        a, sep, b = item.partition(":")
        if not (sep and a and b) or ":" in b:
            raise InputError(f"--ignore-pair needs LINK_A:LINK_B, got {item!r}")
        out.append((a, b))
    return out


def _check_args(args: argparse.Namespace) -> list[str]:
    for flag, path in (("--problems", args.problems), ("--urdf", args.urdf), ("--srdf", args.srdf)):
        if not path.is_file():
            raise InputError(f"{flag}: no such file {path}")
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be >= 1, got {args.limit}")
    if not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise InputError(f"--time-limit must be a number of seconds > 0, got {args.time_limit}")
    names = args.planner or ["de-astar"]
    for name in names:
        reason = planner_error(name)
        if reason:
            raise InputError(reason)
    return list(dict.fromkeys(names))


def row(scenario: str, index: int, planner: str, valid: bool, result: PlanResult | None,
        seconds: float, checker, start: np.ndarray, goal: np.ndarray) -> dict:  # fmt: skip
    """One CSV row; `result` None for a problem that is not valid under this checker."""
    out = {c: "" for c in COLUMNS}
    out.update(scenario=scenario, index=index, planner=planner, valid=int(valid), solved=0)
    if result is None:
        return out
    w = result.waypoints
    out.update(solved=int(result.solved), status=result.status.value, time_s=f"{seconds:.6f}",
               expanded=result.stats.expanded, configs_checked=result.stats.configs_checked,
               reason=result.reason)  # fmt: skip
    for s in STAGES:
        if s in result.stats.seconds:
            out[f"{s}_s"] = f"{result.stats.seconds[s]:.6f}"
            out[f"{s}_length"] = f"{result.stats.lengths.get(s, math.nan):.6f}"
    if result.solved:
        ends = bool(np.array_equal(w[0], start) and np.array_equal(w[-1], goal))
        out.update(length=f"{path_length(w):.6f}", ends_ok=int(ends),
                   recheck_ok=int(path_valid(checker, w, RECHECK_RAD)))  # fmt: skip
    return out


def bench(args: argparse.Namespace, names: list[str]) -> list[dict]:
    """Every (problem, planner) pair of one scenario file, as CSV rows."""
    try:
        scenario = load_scenario(args.problems)
        base = SphereChecker.from_urdf(args.urdf, args.srdf, _pairs(args.ignore_pair))
        planners = {n: make_planner(n) for n in names}
    except ValueError as exc:
        raise InputError(str(exc).splitlines()[0]) from None
    problems = scenario.problems[: args.limit]
    if not problems:
        raise InputError(f"{args.problems}: no problems")
    budget = Budget(max_seconds=args.time_limit)
    first = problems[0]
    warm = base.with_obstacles(first.obstacles)
    rows = []
    for planner in planners.values():
        planner.plan(PlanProblem(warm, first.start, first.goal, budget, seed=first.index))
    for prob in problems:
        checker = base.with_obstacles(prob.obstacles)
        valid = bool(checker.valid(np.vstack([prob.start, prob.goal])).all())
        for name, planner in planners.items():
            result, seconds = None, 0.0
            if valid:
                query = PlanProblem(checker, prob.start, prob.goal, budget, seed=prob.index)
                t0 = time.perf_counter()
                result = planner.plan(query)
                seconds = time.perf_counter() - t0
            rows.append(row(scenario.name, prob.index, name, valid, result, seconds, checker,
                            prob.start, prob.goal))  # fmt: skip
    return rows


def write_csv(rows: list[dict], path: Path) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with path.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
    except OSError as exc:
        raise InputError(f"cannot write {path}: {exc.strerror}") from None


def _num(rows: list[dict], key: str) -> np.ndarray:
    return np.array([float(r[key]) for r in rows if r[key] != ""], dtype=float)


def summary(rows: list[dict]) -> str:
    """The reference table's layout, one row per (scenario, planner), plus total time."""
    head = "| " + " | ".join(SUMMARY_COLUMNS) + " |"
    lines = [head, "|" + "---|" * len(SUMMARY_COLUMNS)]
    keys = list(dict.fromkeys((r["scenario"], r["planner"]) for r in rows))
    for scenario, planner in keys:
        rs = [r for r in rows if (r["scenario"], r["planner"]) == (scenario, planner)]
        valid = [r for r in rs if r["valid"] == 1]
        ok = [r for r in valid if r["solved"] == 1]
        fast = sum(float(r["time_s"]) <= 1.0 for r in ok)
        plan, total = _num(ok, "search_s") * 1e3, _num(ok, "time_s") * 1e3
        refine = total - plan if len(plan) == len(total) else np.array([])
        raw, final = _num(ok, "search_length"), _num(ok, "length")
        bad = sum(r["recheck_ok"] != 1 for r in ok)
        lines.append(
            f"| {scenario} | {planner} | {len(ok)}/{len(valid)} | {fast}/{len(valid)} | "
            f"{_med(plan, '.1f')} | {_pct(plan)} | {_med(refine, '.0f')} | {_med(total, '.1f')} | "
            f"{_mean(raw)} → {_mean(final)} | {bad} |"
        )
    return "\n".join(lines)


def _med(x: np.ndarray, fmt: str) -> str:
    return format(float(np.median(x)), fmt) if len(x) else "-"


def _pct(x: np.ndarray) -> str:
    return f"{np.percentile(x, 95):.0f}" if len(x) else "-"


def _mean(x: np.ndarray) -> str:
    return f"{np.mean(x):.2f}" if len(x) else "-"


def machine_line() -> str:
    h = provenance.host()
    return f"machine: {h['cpu']} ({h['cores']} cores), git {provenance.git_revision()}"


def run(args: argparse.Namespace) -> int:
    names = _check_args(args)
    rows = bench(args, names)
    write_csv(rows, args.out)
    print(machine_line())
    print(summary(rows))
    print(f"{len(rows)} rows -> {args.out}")
    return 0
