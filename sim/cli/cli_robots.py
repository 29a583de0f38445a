"""`picksim robots`: the built-in robots, and how to describe one of your own.

picksim robots                 # the built-in arms
picksim robots --show my.json  # check a robot file and print what picksim reads from it
"""

from __future__ import annotations

import argparse

import numpy as np
import pinocchio as pin

from picksim.robots.arm_description import DEFAULT_ROBOT, builtin_names
from picksim.robots.limits import BASE_JOINTS
from picksim.robots.robot import Robot
from picksim.sim.robot_source import resolve_robot

FILE_HELP = (
    "A robot file (JSON) puts any 6-DoF arm on the base: urdf (path or package://...), "
    "package_root, srdf, flange, mount {xyz, rpy}, home_q, reach_q, limits {velocity, "
    "acceleration, effort, lower, upper}, sphere_counts, drop_geoms; see "
    "picksim/robots/arm_description.py. Its planning spheres are fitted on first use (about a "
    "minute) and cached; give it to run/eval/hold/render as --robot FILE."
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robots", help="list the built-in robots (and check a robot file)",
                       description=FILE_HELP)  # fmt: skip
    p.add_argument("--show", metavar="ROBOT", help="a built-in name or robot file to check")
    p.set_defaults(func=run)


def reach_m(robot: Robot) -> float:
    """Horizontal distance from the first arm joint to the TCP with the arm stretched (q = 0)."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, np.zeros(robot.nq))
    first = len(BASE_JOINTS) + 1  # joint 0 is the universe
    shoulder = data.oMi[first].translation
    return float(np.linalg.norm((data.oMf[robot.tcp_frame_id].translation - shoulder)[:2]))


def _line(robot: Robot) -> str:
    default = " (default)" if robot.name == DEFAULT_ROBOT else ""
    vel = ", ".join(f"{v:g}" for v in robot.limits.velocity[robot.arm_slice])
    return (
        f"{robot.name:8} reach {reach_m(robot):.2f} m  arm velocity limits {vel} rad/s  "
        f"from {robot.arm.source}: {robot.arm.urdf.name}{default}"
    )


def run(args: argparse.Namespace) -> int:
    if args.show:
        robot = resolve_robot(args.show)
        print(_line(robot))
        print(f"  joints {', '.join(robot.joint_names[robot.arm_slice])}")
        print(f"  home {np.round(robot.home_arm_q, 4).tolist()}")
        print(f"  reach {np.round(robot.reach_arm_q, 4).tolist()}")
        print(f"  disabled pairs {len(robot.disabled_pairs)}; spheres {len(robot.spheres.links)}"
              f" links, {robot.spheres.fit_report['total']['spheres']} spheres")  # fmt: skip
        return 0
    for name in builtin_names():
        print(_line(resolve_robot(name)))
    print(FILE_HELP)
    return 0
