"""The metrics of one picking episode, with explicit names and definitions.

- `success_all`        picked / all ripe fruit in the episode;
- `success_reachable`  picked / (fruit for which a valid stance was found, `fruits_reachable`,
                       + fruit never tried because the robot could not move,
                       `fruits_not_attempted`: not known to be unreachable, so they stay in);
- `success_attempts`   picked / fruit whose pick was attempted (stance found, motion started);
- `cycle_time_s`       mean over picked fruit of the time from starting that fruit to the arm
                       back home (or, where the next fruit shares its stance, to the drop:
                       the arm then goes straight on), `with_base` (driving included) and
                       `arm_only`; these add up to the episode's picking time;
- `picks_per_hour`     picked fruit per hour of simulated time;
- `path_length_joint_rad` / `path_length_tcp_m`: executed joint-space arm path and TCP path;
- `robot_obstacle_contacts`: simulation steps in which the robot touched anything but the target
                       fruit (MuJoCo contacts, the ground truth), `max_penetration_m` the deepest;
- `tracking_error_max_rad`: largest |q - q_des| of any moving joint while following a plan;
- `contact_stops`      motions stopped at their first unexpected contact, or where the robot
                       left its tracking tube (then backed out);
- `escapes`            executed motions retraced because the arm could not plan its way home;
- `base_drives`        base drives executed (a fruit picked from the stance of the one before
                       needs none);
- `order`              the visiting order (`planner.pick.order`: nearest, two-opt, de, exact);
- `visit_plan`         the plan the order was chosen on (its values None for the unplanned
                       orders `nearest` and `nearest-each`): `stances` (drives it plans: groups of
                       fruit picked from one stance), `drive_s` (its estimated driving time in
                       the chosen order) and `nearest_drive_s` (nearest-first over the same
                       stances and costs): what the order itself is worth by the planner's
                       own estimate, beside what the episode then measures;
- `safety_net_hits`    planner queries ended by the wall-clock safety net instead of their work
                       budget (their outcome, unlike every other, depends on the machine).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from picksim.sim import provenance


def _ratio(num: int, den: int) -> float | None:
    return num / den if den else None


def _plan(plan) -> dict:
    if plan is None:  # the same keys, so that every order's results share their columns
        return {"stances": None, "drive_s": None, "nearest_drive_s": None}
    return {"stances": len(plan.groups), "drive_s": float(plan.drive_s),
            "nearest_drive_s": float(plan.nearest_drive_s)}  # fmt: skip


def non_finite(value, path: str = "") -> list[str]:
    """The paths (`a.b[2].c`) of every float in `value` (nested dicts and lists) that is inf
    or NaN: strict JSON has no such number, and metrics.json must be written."""
    if isinstance(value, float):
        return [] if np.isfinite(value) else [f"{path} = {value}"]
    if isinstance(value, dict):
        return [p for k, v in value.items() for p in non_finite(v, f"{path}.{k}" if path else k)]
    if isinstance(value, list | tuple):
        return [p for i, v in enumerate(value) for p in non_finite(v, f"{path}[{i}]")]
    return []


def episode_metrics(episode, sim_time_s: float, wall_time_s: float, tcp_path_m: float) -> dict:
    """The metrics of a finished episode (see the module docstring). Raises ValueError naming
    the metric when one is not finite (a defect: `picksim eval` then records the episode as an
    error, with that line, and goes on; it used to stop the whole evaluation with a traceback
    when the store could not write it: trellis seed 12300, `visit_plan.drive_s` = inf)."""
    metrics = _metrics(episode, sim_time_s, wall_time_s, tcp_path_m)
    bad = non_finite(metrics)
    if bad:
        raise ValueError(f"metrics not finite: {', '.join(bad)}")
    return metrics


def _metrics(episode, sim_time_s: float, wall_time_s: float, tcp_path_m: float) -> dict:
    outcomes = episode.outcomes
    picked = [o for o in outcomes if o.picked]
    reachable = sum(o.reachable for o in outcomes)
    attempted = sum(o.attempted for o in outcomes)
    not_attempted = sum(o.not_attempted for o in outcomes)
    total = episode.contacts.total
    stage_seconds = {k: float(v) for k, v in sorted(episode.planner.timer.seconds.items())}
    return {
        "scene": episode.world.scene.name,
        "seed": episode.seed,
        "planner": episode.planner.arm_planner_name,
        "robot": episode.robot.name,
        "fruits_total": len(outcomes),
        "fruits_reachable": reachable,
        "fruits_attempted": attempted,
        "fruits_not_attempted": not_attempted,
        "fruits_picked": len(picked),
        "success_all": _ratio(len(picked), len(outcomes)),
        "success_reachable": _ratio(len(picked), reachable + not_attempted),
        "success_attempts": _ratio(len(picked), attempted),
        "fruit": [dataclasses.asdict(o) for o in outcomes],
        "cycle_time_s": {
            "with_base": float(np.mean([o.cycle_time_s for o in picked])) if picked else None,
            "arm_only": float(np.mean([o.arm_time_s for o in picked])) if picked else None,
        },
        "picks_per_hour": len(picked) / sim_time_s * 3600.0 if sim_time_s > 0 else 0.0,
        "planning_time_s": stage_seconds,
        "path_length_joint_rad": float(sum(o.joint_path_rad for o in outcomes)),
        "path_length_tcp_m": float(tcp_path_m),
        "robot_obstacle_contacts": int(total.steps_in_contact),
        "max_penetration_m": float(total.max_penetration_m),
        "bodies_touched": sorted(total.touched),
        "ik_failures": int(episode.ik_failures),
        "tracking_error_max_rad": float(episode.tracking_error_max),
        "replans": int(episode.replans),
        "contact_stops": int(episode.contact_stops),
        "escapes": int(episode.escapes),
        "base_drives": int(episode.motion.base_drives),
        "order": episode.order,
        "visit_plan": _plan(episode.visit_plan),
        "safety_net_hits": int(episode.planner.safety_net_hits),
        "sim_time_s": float(sim_time_s),
        "wall_time_s": float(wall_time_s),
        "real_time_factor": sim_time_s / wall_time_s if wall_time_s > 0 else None,
        "versions": provenance.versions(),
        "host": provenance.host(),
        "git_revision": provenance.git_revision(),
    }


TIMING_KEYS = (
    "wall_time_s",
    "real_time_factor",
    "planning_time_s",
    "oracle_wall_time_s",
    "host",
    "git_revision",
)
"""Metrics that vary between identical runs (everything else must repeat exactly by seed)."""
