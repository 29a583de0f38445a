"""Turn the user's `--robot` argument (a built-in name or a robot .json file) into a Robot."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from picksim.robots.arm_description import DEFAULT_ROBOT, builtin_names
from picksim.robots.ur_source import RobotDataMissing
from picksim.sim.errors import InputError

if TYPE_CHECKING:
    from picksim.robots.robot import Robot

ROBOT_HELP = (
    f"robot on the base: {', '.join(builtin_names())} (default {DEFAULT_ROBOT}) or a robot .json "
    "file (see `picksim robots`)"
)


def resolve_robot(arg: str = DEFAULT_ROBOT) -> Robot:
    """The robot of `arg`; a bad name or file is an InputError (one line)."""
    from picksim.robots.robot import load_robot  # Pinocchio: loaded when a robot is built

    try:
        return load_robot(arg)
    except (ValueError, RobotDataMissing) as exc:
        raise InputError(str(exc)) from None


def robot_arg(arg: str) -> str:
    """`arg` checked (the robot is built now, so a bad one fails before any episode, and a
    robot file's spheres are fitted once here, not in every worker); a robot file's path made
    absolute, so worker processes find it from any folder."""
    resolve_robot(arg)
    return arg if arg in builtin_names() else str(Path(arg).resolve())
