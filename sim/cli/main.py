"""The `picksim` command line: one subcommand per job, each in its own module.

Every subcommand module exposes `register(subparsers)`, which adds its parser and sets
`func(args) -> int`. Bad input anywhere raises `InputError` (or a subclass of ValueError from
scene loading) and becomes one line on stderr with exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys

from picksim.scenes.validate import SceneError
from picksim.sim.errors import InputError

EXIT_BAD_INPUT = 2


class _OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is a single line (argparse prints usage + message)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    from picksim.sim.cli import (
        cli_eval,
        cli_grid_bench,
        cli_mbm_bench,
        cli_planners,
        cli_reach,
        cli_render,
        cli_robots,
        cli_run,
        cli_scenes,
        cli_warm,
    )

    parser = _OneLineParser(prog="picksim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)
    modules = (cli_scenes, cli_run, cli_reach, cli_eval, cli_grid_bench, cli_mbm_bench, cli_warm)
    modules += (cli_planners,)
    modules += (cli_render,)
    modules += (cli_robots,)
    for module in modules:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (InputError, SceneError) as exc:
        sys.stderr.write(f"picksim: error: {exc}\n")
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        sys.stderr.write("picksim: interrupted\n")
        return 130


if __name__ == "__main__":
    raise SystemExit(main())
