"""`picksim run`: the picking episode; `picksim hold`: compile, hold the start pose, record.

Both write `DIR/episode.rrd` (unless --no-record) and `DIR/metrics.json`, all-or-nothing.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from picksim.planner.pick.order import DEFAULT_ORDER, NEAREST, ORDERS
from picksim.robots.robot import load_robot
from picksim.sim import provenance
from picksim.sim.episode.hold_episode import run_hold
from picksim.sim.errors import InputError
from picksim.sim.evaluation.episode_job import check_episode_args, run_pick
from picksim.sim.evaluation.summary import print_summary
from picksim.sim.outputs import staged_outputs, write_json
from picksim.sim.recording.recording import DEFAULT_RATE_HZ, EpisodeRecorder
from picksim.sim.scene_source import DEFAULT_SCENE, DEFAULT_SEED, resolve_scene
from picksim.sim.world import build_world

DEFAULT_PLANNER = "de-astar"


def add_order_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--order", choices=[NEAREST, *(o for o in ORDERS if o != NEAREST)],
        default=DEFAULT_ORDER,
        help=f"visiting order of the fruit (default {DEFAULT_ORDER}; nearest: the greedy baseline)",
    )  # fmt: skip


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scene", default=DEFAULT_SCENE, help="generator name or scene .json file")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--out", type=Path, default=Path("out/run"), help="output folder")
    p.add_argument("--log-rate", type=float, default=DEFAULT_RATE_HZ, help="recording Hz")
    p.add_argument("--no-record", action="store_true", help="write metrics only")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run one picking episode and record it")
    _common(p)
    p.add_argument("--fruits", type=int, default=None, help="pick at most K fruit")
    p.add_argument("--planner", default=DEFAULT_PLANNER, help="arm planner name")
    p.add_argument("--sway", type=float, default=0.0, help="fruit sway amplitude (m)")
    add_order_argument(p)
    p.set_defaults(func=run)
    p = sub.add_parser("hold", help="compile a scene with the robot and hold the start pose")
    _common(p)
    p.add_argument("--duration", type=float, default=3.0, help="simulated seconds")
    p.set_defaults(func=hold)


def _check_common(args: argparse.Namespace) -> None:
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    if not (math.isfinite(args.log_rate) and 0 < args.log_rate <= 1000):
        raise InputError(f"--log-rate must be in (0, 1000] Hz, got {args.log_rate}")


def run(args: argparse.Namespace) -> int:
    _check_common(args)
    check_episode_args(args.planner, args.fruits, args.sway)
    scene = resolve_scene(args.scene, args.seed)
    with staged_outputs(args.out) as stage:
        rrd = None if args.no_record else stage / "episode.rrd"
        metrics = run_pick(
            scene, args.seed, args.planner, args.fruits, args.sway, rrd, args.log_rate,
            order=args.order,
        )  # fmt: skip
        write_json(stage / "metrics.json", metrics)
    print_summary(metrics, args.out)
    return 0


def hold(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    _check_common(args)
    if not (math.isfinite(args.duration) and 0 < args.duration <= 3600):
        raise InputError(f"--duration must be in (0, 3600] s, got {args.duration}")
    scene = resolve_scene(args.scene, args.seed)
    world = build_world(scene, load_robot())
    with staged_outputs(args.out) as stage:
        recorder = None
        if not args.no_record:
            recorder = EpisodeRecorder(world, stage / "episode.rrd", rate_hz=args.log_rate)
        try:
            metrics = run_hold(world, args.duration, recorder)
        finally:
            if recorder is not None:
                recorder.close()
        metrics.update(
            scene=scene.name,
            generator=scene.generator,
            seed=scene.seed,
            fruits_total=len(scene.fruit),
            wall_time_s=time.perf_counter() - t0,
            versions=provenance.versions(),
            host=provenance.host(),
            git_revision=provenance.git_revision(),
        )
        write_json(stage / "metrics.json", metrics)
    print(
        f"{scene.name}: simulated {metrics['sim_time_s']:.2f} s in {metrics['wall_time_s']:.2f} s"
        f" wall, joint drift {metrics['max_joint_drift']:.1e}, robot contacts "
        f"{metrics['robot_contact_steps']} -> {args.out}"
    )
    return 0
