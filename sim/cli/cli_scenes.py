"""`picksim scenes` lists the generators; `picksim scene NAME --seed N --out FILE` exports one."""

from __future__ import annotations

import argparse
from pathlib import Path

from picksim.scenes import generators
from picksim.scenes.io import save_scene
from picksim.sim.errors import InputError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scenes", help="list the scene generators")
    p.set_defaults(func=list_scenes)
    p = sub.add_parser("scene", help="generate a scene and write it as JSON")
    p.add_argument("name", help="generator name (see `picksim scenes`)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, required=True, help="scene .json file to write")
    p.set_defaults(func=export_scene)


def list_scenes(args: argparse.Namespace) -> int:
    for name in sorted(generators.GENERATORS):
        doc = (generators.GENERATORS[name].__doc__ or "").strip().splitlines()
        print(f"{name:10s} {doc[0] if doc else ''}")
    return 0


def export_scene(args: argparse.Namespace) -> int:
    if args.name not in generators.GENERATORS:
        names = ", ".join(sorted(generators.GENERATORS))
        raise InputError(f"unknown generator {args.name!r} (known: {names})")
    if args.seed < 0:
        raise InputError(f"--seed must be >= 0, got {args.seed}")
    scene = generators.generate(args.name, args.seed)
    try:
        save_scene(scene, args.out)
    except OSError as exc:
        raise InputError(f"cannot write {args.out}: {exc.strerror}") from exc
    print(
        f"{args.name} seed {args.seed}: {len(scene.primitives)} obstacles, "
        f"{len(scene.fruit)} fruit -> {args.out}"
    )
    return 0
