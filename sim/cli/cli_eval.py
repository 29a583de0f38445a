"""`picksim eval`: every (scene, seed, planner, sway) episode through `run_episode`, on a local
process pool or Ray, stored as each finishes (crash-safe, `--resume`), then tables, a Markdown
report and plots.

    picksim eval --scene orchard --seeds 0:20 --planner de-astar --planner astar --workers 2 \\
        --out out/eval
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

from picksim.planner.pick.order_names import DEFAULT_ORDER
from picksim.robots.arm_description import DEFAULT_ROBOT
from picksim.sim import provenance
from picksim.sim.cli.cli_run import add_order_argument
from picksim.sim.errors import InputError
from picksim.sim.evaluation.eval_backends import BACKENDS, open_backend, run_specs
from picksim.sim.evaluation.eval_store import ResultStore, result_row, sort_key
from picksim.sim.outputs import atomic_write
from picksim.sim.recording.defaults import DEFAULT_RATE_HZ, RECORD_MODES
from picksim.sim.robot_source import ROBOT_HELP, robot_arg
from picksim.sim.scene_source import resolve_scene

if TYPE_CHECKING:  # the episode machinery loads once the arguments are read (a bad flag: 0.3 s)
    from picksim.sim.evaluation.episode_job import EpisodeSpec

DEFAULT_PLANNER = "de-astar"
CSV_EVERY_S = 5.0
"""While running, results.csv is rewritten at most this often (episodes/ is stored at once)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("eval", help="run many seeded episodes and report statistics")
    p.add_argument("--scene", action="append", required=True, help="generator or .json; repeat")
    p.add_argument("--seeds", required=True, help="half-open seed range A:B (like range(A, B))")
    p.add_argument("--planner", action="append", help=f"repeatable (default {DEFAULT_PLANNER})")
    p.add_argument("--robot", default=DEFAULT_ROBOT, help=ROBOT_HELP)
    p.add_argument("--sway", action="append", type=float, help="amplitude m; repeat to sweep")
    p.add_argument("--fruits", type=int, default=None, help="pick at most K fruit per episode")
    p.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="parallel episodes, one thread each (default: the number of cores)",
    )
    p.add_argument("--backend", choices=BACKENDS, default="local")
    p.add_argument("--address", default=None, help="Ray cluster address ('auto': the local one)")
    p.add_argument("--record", choices=RECORD_MODES, default="none", help="which .rrd to keep")
    p.add_argument("--log-rate", type=float, default=DEFAULT_RATE_HZ, help="recording Hz")
    p.add_argument("--resume", action="store_true", help="continue an interrupted evaluation")
    p.add_argument(
        "--oracle",
        action="store_true",
        help="also run the reachability oracle on each episode's fruit (slow; see picksim reach)",
    )
    add_order_argument(p)
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--out", type=Path, required=True, help="output folder")
    p.set_defaults(func=run)


def parse_seeds(text: str) -> range:
    """`A:B` -> range(A, B) with 0 <= A < B; anything else is an InputError."""
    parts = text.split(":")
    try:
        a, b = (int(x) for x in parts) if len(parts) == 2 else (None, None)
    except ValueError:
        a = b = None
    if a is None or b is None or not 0 <= a < b:
        raise InputError(f"--seeds must be A:B with 0 <= A < B (half-open), got {text!r}")
    return range(a, b)


def _specs(args: argparse.Namespace, seeds: range, out: Path) -> list[EpisodeSpec]:
    from picksim.sim.evaluation.episode_job import EpisodeSpec

    return [
        EpisodeSpec(
            scene=scene,
            seed=seed,
            planner=planner,
            fruits=args.fruits,
            sway=sway,
            record=args.record,
            recordings_dir=str(out / "recordings"),
            log_rate_hz=args.log_rate,
            oracle=getattr(args, "oracle", False),
            order=getattr(args, "order", DEFAULT_ORDER),
            robot=getattr(args, "robot", DEFAULT_ROBOT),
        )
        for scene, planner, sway, seed in itertools.product(
            args.scene, args.planner, args.sway, seeds
        )
    ]


def _check(args: argparse.Namespace) -> range:
    from picksim.sim.evaluation.episode_job import check_episode_args

    seeds = parse_seeds(args.seeds)
    args.planner = args.planner or [DEFAULT_PLANNER]
    args.sway = args.sway or [0.0]
    for planner, sway in itertools.product(args.planner, args.sway):
        check_episode_args(planner, args.fruits, sway)
    for scene in args.scene:
        resolve_scene(scene, seeds.start)  # unknown names and bad files fail here, before any run
    args.robot = robot_arg(getattr(args, "robot", DEFAULT_ROBOT))
    if args.workers < 1:
        raise InputError(f"--workers must be >= 1, got {args.workers}")
    if args.address and args.backend != "ray":
        raise InputError("--address needs --backend ray")
    if not (math.isfinite(args.log_rate) and 0 < args.log_rate <= 1000):
        raise InputError(f"--log-rate must be in (0, 1000] Hz, got {args.log_rate}")
    if args.backend == "ray":
        try:
            import ray  # noqa: F401
        except ImportError as exc:
            raise InputError(
                "--backend ray needs the ray extra: pip install 'picksim[ray]'"
            ) from exc
    for name, values in (("--scene", args.scene), ("--planner", args.planner)):
        if len(set(values)) != len(values):
            raise InputError(f"{name} given twice: {', '.join(values)}")
    if len(set(args.sway)) != len(args.sway):
        raise InputError("--sway given twice")
    return seeds


def settings_of(args: argparse.Namespace) -> dict:
    out = {
        "settings": {
            "scenes": list(args.scene),
            "seeds": args.seeds,
            "planners": list(args.planner),
            "sways": list(args.sway),
            "fruits": args.fruits,
            "record": args.record,
            "log_rate_hz": args.log_rate,
        },
        "provenance": {
            "versions": provenance.versions(),
            "host": provenance.host(),
            "git_revision": provenance.git_revision(),
        },
    }
    if getattr(args, "robot", DEFAULT_ROBOT) != DEFAULT_ROBOT:  # earlier folders still --resume
        out["settings"]["robot"] = args.robot
    if getattr(args, "oracle", False):  # only when set: earlier folders still --resume
        out["settings"]["oracle"] = True
    return out


def finish(store: ResultStore, rows: list[dict], settings: dict) -> list[str]:
    """Write results.parquet, the plots, the pictures and report.md; return the plot names."""
    from picksim.sim.evaluation.eval_pictures import write_pictures
    from picksim.sim.evaluation.eval_plots import write_plots
    from picksim.sim.evaluation.eval_report import render_report

    store.write_csv(rows)
    store.write_parquet(rows)
    plots = write_plots(rows, store.out)
    pictures = write_pictures(rows, store.out)
    report = render_report(rows, settings, plots, pictures)
    atomic_write(store.out / "report.md", report.encode())
    return plots


def run(args: argparse.Namespace) -> int:
    seeds = _check(args)
    settings = settings_of(args)
    # The backend first (Ray joined or started), then the output folder: an --address where no
    # cluster answers is one line, exit 2, and nothing written.
    with open_backend(args.backend, args.workers, args.address):
        return _run(args, seeds, settings)


def _run(args: argparse.Namespace, seeds: range, settings: dict) -> int:
    store = ResultStore(args.out)
    results = store.open(settings, args.resume)
    specs = _specs(args, seeds, args.out)
    wanted = {s.key for s in specs}
    todo = [s for s in specs if s.key not in results]
    rows = {k: result_row(v) for k, v in results.items() if k in wanted}
    last_csv = [0.0]
    from tqdm import tqdm

    bar = tqdm(
        total=len(specs),
        initial=len(specs) - len(todo),
        unit="episode",
        file=sys.stderr,
        disable=args.no_progress,
        dynamic_ncols=True,
    )

    def on_result(result: dict) -> None:
        store.add(result)
        rows[result["key"]] = result_row(result)
        if time.monotonic() - last_csv[0] >= CSV_EVERY_S:
            store.write_csv(_sorted(rows))
            last_csv[0] = time.monotonic()
        bar.update(1)
        if result["status"] != "ok":
            bar.write(f"picksim: episode {result['key']} failed: {result['error']}")

    try:
        run_specs(todo, args.backend, args.workers, on_result, args.address)
    except KeyboardInterrupt:
        bar.close()
        sys.stderr.write(
            f"picksim: interrupted with {len(rows)}/{len(specs)} episodes stored in "
            f"{args.out}; continue with --resume\n"
        )
        return 130
    bar.close()
    table = _sorted(rows)
    finish(store, table, settings)
    _print_summary(table, args.out)
    return 0


def _sorted(rows: dict[str, dict]) -> list[dict]:
    return sorted(rows.values(), key=sort_key)


def _print_summary(rows: list[dict], out: Path) -> None:
    from picksim.sim.evaluation.eval_stats import summarise

    print(f"{'scene':<12} {'planner':<16} {'sway':>5} {'episodes':>8} {'success':>8}  95% CI")
    for g in summarise(rows):
        lo, hi = g.success_reachable_ci
        ci = "n/a" if math.isnan(lo) else f"[{100 * lo:.1f}, {100 * hi:.1f}]"
        ok = f"{g.episodes - g.errors}/{g.episodes}"
        sr = "n/a" if math.isnan(g.success_reachable) else f"{100 * g.success_reachable:.1f}%"
        print(f"{g.scene:<12} {g.planner:<16} {g.sway:>5g} {ok:>8} {sr:>8}  {ci}")
    errors = sum(r["status"] != "ok" for r in rows)
    if errors:
        print(f"{errors} episodes ended in an error (column 'error' of results.csv)")
    print(f"-> {out}/results.csv, results.parquet, report.md")
