"""Kinematics figures of the robot model: Pinocchio vs MuJoCo TCP error, FK cost, IK success and
time (full pose, position + approach axis, position only; arm-only and whole-body).

    .venv/bin/python scripts/bench_kinematics.py --n 500
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np

from picksim.robots.ik import IKSolver, IKTarget
from picksim.robots.mujoco_builder import add_robot_to_spec
from picksim.robots.robot import load_robot
from picksim.sim import provenance


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=500)
    args = ap.parse_args()
    robot = load_robot()
    spec = mujoco.MjSpec()
    spec.compiler.degree = False
    add_robot_to_spec(spec, robot)
    model = spec.compile()
    data = mujoco.MjData(model)
    site = model.site("tcp").id
    rng = np.random.default_rng(0)
    lo, hi = np.maximum(robot.limits.lower, -5), np.minimum(robot.limits.upper, 5)
    qs = rng.uniform(lo, hi, size=(args.n, robot.nq))
    worst = 0.0
    for q in qs:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        pose = robot.tcp_pose(q)
        worst = max(
            worst,
            float(np.abs(pose.translation - data.site_xpos[site]).max()),
            float(np.abs(pose.rotation - data.site_xmat[site].reshape(3, 3)).max()),
        )
    pdata = robot.model.createData()
    t0 = time.perf_counter()
    for q in qs:
        robot.tcp_pose(q, pdata)
    fk_us = (time.perf_counter() - t0) / len(qs) * 1e6
    print(f"machine: {provenance.host()['cpu']}, {provenance.host()['cores']} cores")
    print(
        f"TCP pose, Pinocchio vs MuJoCo over {args.n} random configurations: "
        f"max abs error {worst:.2e}; Pinocchio TCP FK {fk_us:.1f} us/call (with Python)"
    )
    solver = IKSolver(robot)
    print("target kind     mode         solved    median ms  p95 ms  max residual (solved)")
    for kind in ("pose", "axis", "position"):
        for mode in ("arm", "whole-body"):
            ok, times, res_max = 0, [], 0.0
            for _ in range(args.n):
                arm = rng.uniform(-np.pi, np.pi, 6)
                base = rng.uniform(-1, 1, 3) if mode == "whole-body" else np.zeros(3)
                q = robot.configuration(*base, arm)
                pose = robot.tcp_pose(q)
                target = {
                    "pose": IKTarget(pose.translation, rotation=pose.rotation),
                    "axis": IKTarget(pose.translation, axis=pose.rotation[:, 2]),
                    "position": IKTarget(pose.translation),
                }[kind]
                t0 = time.perf_counter()
                res = solver.solve(target, robot.configuration(0, 0, 0), mode=mode, rng=rng)
                times.append(time.perf_counter() - t0)
                if res.ok:
                    ok += 1
                    res_max = max(res_max, res.residual)
            t = np.array(times) * 1e3
            print(
                f"{kind:15s} {mode:11s} {ok:4d}/{args.n}  {np.median(t):9.2f} "
                f"{np.percentile(t, 95):7.2f}  {res_max:.1e}"
            )


if __name__ == "__main__":
    main()
