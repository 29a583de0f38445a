"""`picksim reach`: the reachability oracle on a scene's ripe fruit, to one JSON file.

    picksim reach --scene trellis --seed 100 --fruits 4 --out out/reach.json

For each fruit (sorted by name, the first --fruits of them: the fruit an episode with that cap
picks): whether ANY stance passes the stance search's tests against the static world (from the
robot's start pose; other fruit are not obstacles), and why (the stance found, or the failures
counted by reason). See planner/pick/reach_oracle.py. The file is written atomically; bad input
is one line, exit 2, and nothing written.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from picksim.planner.pick.reach_oracle import DEFAULT_MAX_IK_SOLVES
from picksim.sim.errors import InputError
from picksim.sim.evaluation.episode_job import run_reach
from picksim.sim.outputs import atomic_write
from picksim.sim.scene_source import DEFAULT_SCENE, DEFAULT_SEED, resolve_scene


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("reach", help="which fruit can any stance reach (exhaustive oracle)")
    p.add_argument("--scene", default=DEFAULT_SCENE, help="generator name or scene .json file")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--fruits", type=int, default=None, help="the first K ripe fruit by name")
    p.add_argument(
        "--max-ik-solves",
        type=int,
        default=DEFAULT_MAX_IK_SOLVES,
        help=f"IK solves per fruit (default {DEFAULT_MAX_IK_SOLVES}: the whole search space)",
    )
    p.add_argument("--out", type=Path, required=True, help="JSON file to write")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    if args.fruits is not None and args.fruits < 1:
        raise InputError(f"--fruits must be >= 1, got {args.fruits}")
    if args.max_ik_solves < 1:
        raise InputError(f"--max-ik-solves must be >= 1, got {args.max_ik_solves}")
    out = Path(args.out)
    if out.is_dir():
        raise InputError(f"--out {out} is a folder: give a .json file")
    if not out.parent.is_dir():
        raise InputError(f"cannot write {out}: folder {out.parent} does not exist")
    scene = resolve_scene(args.scene, args.seed)
    report = run_reach(scene, args.seed, args.fruits, args.max_ik_solves)
    text = json.dumps(report, indent=2, sort_keys=True, allow_nan=False) + "\n"
    try:
        atomic_write(out, text.encode())
    except OSError as exc:
        raise InputError(f"cannot write {out}: {exc.strerror}") from exc
    print_table(report, out)
    return 0


def print_table(report: dict, out: Path) -> None:
    print(f"{'fruit':<16} {'reach':<6} {'ik':>6} {'s':>6}  stance / why not")
    for f in report["fruit"]:
        why = f["why"]
        if f["reachable"]:
            s = why["stance"]
            base = ", ".join(f"{v:.2f}" for v in s["base"])
            note = f"base ({base}), bearing {s['bearing_deg']:.0f}, tilt {s['tilt_deg']:.0f} deg"
            note += f" [{why['level']}]"
        else:
            note = f"{why['reason']} ({why['search']})"
        flag = "yes" if f["reachable"] else "no"
        print(f"{f['name']:<16} {flag:<6} {why['ik_solves']:>6} {f['wall_time_s']:>6.2f}  {note}")
    n, k = report["fruits_total"], report["fruits_reachable"]
    per = report["oracle_s_per_fruit"]
    print(
        f"{report['scene']}: {k}/{n} fruit reachable by some stance, "
        f"{report['ik_solves']} IK solves, {report['wall_time_s']:.1f} s wall"
        f"{f' ({per:.2f} s per fruit)' if per is not None else ''} -> {out}"
    )
