"""`picksim render`: offscreen pictures of a scene with the robot at its start pose, from set
viewpoints, in one PNG (the views side by side, three to a row).

    picksim render --scene orchard --seed 3 --out orchard3.png --view overview --view top

Bad input (unknown scene, bad seed, size or view, an --out that cannot be written) is one line
and exit 2 with no file written; no OpenGL here is one line and exit 1.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from picksim.robots.arm_description import DEFAULT_ROBOT
from picksim.sim.errors import InputError
from picksim.sim.render.gl import RenderUnavailable, backend
from picksim.sim.render.pictures import scene_picture
from picksim.sim.render.png import write_png
from picksim.sim.render.renderer import MAX_SIZE, MIN_SIZE
from picksim.sim.render.views import DEFAULT_VIEWS, VIEWS
from picksim.sim.robot_source import ROBOT_HELP, resolve_robot
from picksim.sim.scene_source import DEFAULT_SCENE, DEFAULT_SEED, resolve_scene
from picksim.sim.world import build_world

EXIT_NO_GL = 1


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="render a scene offscreen to a PNG")
    p.add_argument("--scene", default=DEFAULT_SCENE, help="generator name or scene .json file")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED)
    p.add_argument("--robot", default=DEFAULT_ROBOT, help=ROBOT_HELP)
    p.add_argument("--out", type=Path, required=True, help="PNG file to write")
    p.add_argument("--width", type=int, default=640, help="pixels per view (default 640)")
    p.add_argument("--height", type=int, default=480, help="pixels per view (default 480)")
    p.add_argument(
        "--view",
        action="append",
        choices=VIEWS,
        help=f"repeatable, in grid order (default: {' '.join(DEFAULT_VIEWS)})",
    )
    p.set_defaults(func=run)


def check_out(path: Path) -> None:
    """An --out that is a .png in an existing, writable folder (InputError otherwise)."""
    if path.suffix.lower() != ".png":
        raise InputError(f"--out must be a .png file, got {path}")
    if path.is_dir():
        raise InputError(f"--out {path} is a folder")
    folder = path.parent
    if not folder.is_dir():
        raise InputError(f"cannot write {path}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise InputError(f"cannot write {path}: folder {folder} is not writable")


def _check(args: argparse.Namespace) -> None:
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    for name in ("width", "height"):
        value = getattr(args, name)
        if not MIN_SIZE <= value <= MAX_SIZE:
            raise InputError(f"--{name} must be in [{MIN_SIZE}, {MAX_SIZE}] pixels, got {value}")
    check_out(args.out)


def run(args: argparse.Namespace) -> int:
    t0 = time.perf_counter()
    _check(args)
    views = tuple(args.view or DEFAULT_VIEWS)
    scene = resolve_scene(args.scene, args.seed)
    world = build_world(scene, resolve_robot(args.robot))
    try:
        image = scene_picture(world, args.width, args.height, views)
    except RenderUnavailable as exc:
        sys.stderr.write(f"picksim: cannot render: {exc}\n")
        return EXIT_NO_GL
    try:
        write_png(args.out, image)
    except OSError as exc:
        raise InputError(f"cannot write {args.out}: {exc.strerror or exc}") from exc
    print(
        f"{scene.name}: {len(views)} views ({', '.join(views)}), {args.width}x{args.height} "
        f"each, MUJOCO_GL={backend()}, {time.perf_counter() - t0:.1f} s -> {args.out}"
    )
    return 0
