"""The `picksim` command line: one subcommand per job, each in its own module.

Every subcommand module exposes `register(subparsers)`, which adds its parser and sets
`func(args) -> int`; only the module of the subcommand asked for is imported (`SUBCOMMANDS`).
Bad input anywhere raises `InputError` (or a subclass of ValueError from scene loading) and
becomes one line on stderr with exit code 2, never a traceback.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from importlib import import_module

from picksim.scenes.validate import SceneError
from picksim.sim.errors import InputError

EXIT_BAD_INPUT = 2


class _OneLineParser(argparse.ArgumentParser):
    """argparse, but a usage error is a single line (argparse prints usage + message)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise SystemExit(EXIT_BAD_INPUT)


SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "scenes": ("cli_scenes", "list the scene generators"),
    "scene": ("cli_scenes", "generate a scene and write it as JSON"),
    "run": ("cli_run", "run one picking episode and record it"),
    "hold": ("cli_run", "compile a scene with the robot and hold the start pose"),
    "reach": ("cli_reach", "which fruit can any stance reach (exhaustive oracle)"),
    "eval": ("cli_eval", "run many seeded episodes and report statistics"),
    "grid-bench": ("cli_grid_bench", "run grid A* variants on a Moving AI .map/.scen pair"),
    "mbm-bench": ("cli_mbm_bench", "benchmark arm planners on MotionBenchMaker problems"),
    "warm": ("cli_warm", "compile and cache the numba kernels (make install runs it)"),
    "planners": ("cli_planners", "list the arm planners: built-in and from plugins"),
    "render": ("cli_render", "render a scene offscreen to a PNG"),
    "robots": ("cli_robots", "list the built-in robots (and check a robot file)"),
}
"""Each subcommand: the module that registers it (`sim/cli/<module>.py`) and its one-line
help, so that `picksim --help` or a mistyped subcommand answers without importing MuJoCo,
Pinocchio, numba and Rerun (3 s); a test keeps this table and the modules in step."""


def _named(argv: Sequence[str]) -> str | None:
    """The subcommand `argv` names: its first word that is not an option."""
    return next((word for word in argv if not word.startswith("-")), None)


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The `picksim` parser. With `argv`, only the module of the subcommand it names is
    imported and registered (the others are listed by name and help); without, every one."""
    parser = _OneLineParser(prog="picksim", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_OneLineParser)
    named = None if argv is None else _named(argv)
    chosen = None if named not in SUBCOMMANDS else SUBCOMMANDS[named][0]
    registered: set[str] = set()
    for name, (module, help_line) in SUBCOMMANDS.items():
        if argv is None or module == chosen:
            if module not in registered:
                import_module(f"picksim.sim.cli.{module}").register(sub)
                registered.add(module)
        else:
            sub.add_parser(name, help=help_line)
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv)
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
