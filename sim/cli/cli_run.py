"""`picksim run`: the picking episode; `picksim hold`: compile, hold the start pose, record.

Both write `DIR/episode.rrd` (unless --no-record) and `DIR/metrics.json`, all-or-nothing.
`run --connect [URL]` / `run --spawn [PORT]` also stream the episode live to a Rerun viewer.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from picksim.planner.pick.order_names import DEFAULT_ORDER, EPISODE_ORDERS
from picksim.robots.arm_description import DEFAULT_ROBOT
from picksim.sim import provenance
from picksim.sim.errors import InputError
from picksim.sim.outputs import staged_outputs, write_json
from picksim.sim.recording.defaults import DEFAULT_RATE_HZ, DEFAULT_VIEWER_PORT, DEFAULT_VIEWER_URL
from picksim.sim.robot_source import ROBOT_HELP, resolve_robot, robot_arg
from picksim.sim.scene_source import DEFAULT_SCENE, DEFAULT_SEED, resolve_scene

# MuJoCo, Pinocchio and Rerun load once the arguments are read: a bad flag answers in 0.3 s.

DEFAULT_PLANNER = "de-astar"


def add_order_argument(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--order", choices=EPISODE_ORDERS,
        default=DEFAULT_ORDER,
        help=f"visiting order of the fruit (default {DEFAULT_ORDER}; nearest: the greedy baseline;"
        " nearest-each: nearest-first, a drive to a stance of its own for every fruit)",
    )  # fmt: skip


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scene", default=DEFAULT_SCENE, help="generator name or scene .json file")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--robot", default=DEFAULT_ROBOT, help=ROBOT_HELP)
    p.add_argument("--out", type=Path, default=Path("out/run"), help="output folder")
    p.add_argument("--log-rate", type=float, default=DEFAULT_RATE_HZ, help="recording Hz")
    p.add_argument("--no-record", action="store_true", help="write metrics only")


def _url_arg(text: str) -> str:
    from picksim.sim.recording.recording import stream_url

    try:
        return stream_url(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _port_arg(text: str) -> int:
    if not text.isdigit() or not 0 < int(text) < 65536:
        raise argparse.ArgumentTypeError(f"not a port number: {text!r}")
    return int(text)


def add_live_arguments(p: argparse.ArgumentParser) -> None:
    """--connect [URL] / --spawn [PORT]: stream the episode live to a Rerun viewer as well."""
    live = p.add_mutually_exclusive_group()
    live.add_argument(
        "--connect", nargs="?", const=DEFAULT_VIEWER_URL, default=None, type=_url_arg,
        metavar="URL",
        help=f"also stream the episode live to a running Rerun viewer or server (`rerun`) at URL"
        f" (default {DEFAULT_VIEWER_URL}); episode.rrd is written as usual (with --no-record:"
        " the stream only). Nothing listening at URL: exit 2 before the episode starts; a"
        " stream that drops during the run: the run goes on, ends with a one-line warning, and"
        " the file is complete",
    )  # fmt: skip
    live.add_argument(
        "--spawn", nargs="?", const=DEFAULT_VIEWER_PORT, default=None, type=_port_arg,
        metavar="PORT",
        help=f"start a Rerun Viewer (Rerun's spawn; one already listening on PORT, default"
        f" {DEFAULT_VIEWER_PORT}, is reused) and stream to it as --connect does; a viewer that"
        " cannot start or listen (e.g. no display): exit 2 before the episode starts",
    )  # fmt: skip


def _live_url(args: argparse.Namespace) -> str | None:
    """The gRPC URL to stream to (a viewer spawned now if asked), None for a file-only run.
    Raises InputError when nothing listens there."""
    from picksim.sim.recording.recording import check_reachable, spawn_viewer

    if args.spawn is not None:
        return spawn_viewer(args.spawn)
    if args.connect is not None:
        check_reachable(args.connect)
    return args.connect


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run one picking episode and record it")
    _common(p)
    p.add_argument("--fruits", type=int, default=None, help="pick at most K fruit")
    p.add_argument("--planner", default=DEFAULT_PLANNER, help="arm planner name")
    p.add_argument("--sway", type=float, default=0.0, help="fruit sway amplitude (m)")
    add_order_argument(p)
    add_live_arguments(p)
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
    from picksim.sim.evaluation.episode_job import check_episode_args, run_pick
    from picksim.sim.evaluation.summary import print_summary

    _check_common(args)
    check_episode_args(args.planner, args.fruits, args.sway)
    scene = resolve_scene(args.scene, args.seed)
    robot = robot_arg(args.robot)
    live_url = _live_url(args)
    with staged_outputs(args.out) as stage:
        rrd = None if args.no_record else stage / "episode.rrd"
        metrics = run_pick(
            scene, args.seed, args.planner, args.fruits, args.sway, rrd, args.log_rate,
            order=args.order, live_url=live_url, robot=robot,
        )  # fmt: skip
        write_json(stage / "metrics.json", metrics)
    print_summary(metrics, args.out)
    return 0


def hold(args: argparse.Namespace) -> int:
    from picksim.sim.episode.hold_episode import run_hold
    from picksim.sim.recording.recording import EpisodeRecorder
    from picksim.sim.world import build_world

    t0 = time.perf_counter()
    _check_common(args)
    if not (math.isfinite(args.duration) and 0 < args.duration <= 3600):
        raise InputError(f"--duration must be in (0, 3600] s, got {args.duration}")
    scene = resolve_scene(args.scene, args.seed)
    world = build_world(scene, resolve_robot(args.robot))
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
            robot=world.robot.name,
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
