"""One picking episode as a pure job: `run_episode(spec) -> result`.

`picksim run` and `picksim eval` (every backend) go through `run_pick`, so an episode gives the
same metrics whether it runs alone, in a process pool or as a Ray task. Randomness comes only
from the spec's seed. The robot model is loaded once per process and reused (it is read-only).
`run_reach` is the reachability oracle's job (`picksim reach`, and `picksim eval --oracle`, which
adds its verdict on each fruit of the episode to the episode's metrics).
"""

from __future__ import annotations

import math
import os
import time
import traceback
from collections.abc import Mapping
from dataclasses import asdict, dataclass
from functools import cache
from pathlib import Path
from typing import Any

from picksim.planner.pick.order_names import DEFAULT_ORDER, EPISODE_ORDERS
from picksim.planner.pick.reach_oracle import DEFAULT_MAX_IK_SOLVES, ReachOracle, ripe_fruit
from picksim.planner.registry import planner_error
from picksim.robots.arm_description import DEFAULT_ROBOT
from picksim.robots.robot import Robot
from picksim.scenes.model import Scene
from picksim.sim import provenance
from picksim.sim.episode.hold_episode import check_start
from picksim.sim.episode.pick_episode import PickEpisode
from picksim.sim.errors import InputError
from picksim.sim.evaluation.episode_metrics import episode_metrics
from picksim.sim.recording.defaults import DEFAULT_RATE_HZ
from picksim.sim.recording.recording import EpisodeRecorder
from picksim.sim.robot_source import resolve_robot
from picksim.sim.scene_source import resolve_scene
from picksim.sim.world import build_world

MAX_SWAY_M = 0.2


def check_episode_args(
    planner: str, fruits: int | None, sway_m: float, order: str = DEFAULT_ORDER
) -> None:
    """Raise InputError (one line) for an unknown or broken planner (a plugin's: see
    `planner.registry`), an unknown order, a fruit cap < 1 or a bad sway."""
    if order not in EPISODE_ORDERS:
        raise InputError(f"unknown order {order!r} (known: {', '.join(EPISODE_ORDERS)})")
    if fruits is not None and fruits < 1:
        raise InputError(f"--fruits must be >= 1, got {fruits}")
    reason = planner_error(planner)  # a plugin is imported and built here, once
    if reason:
        raise InputError(reason)
    if not (math.isfinite(sway_m) and 0.0 <= sway_m <= MAX_SWAY_M):
        raise InputError(f"--sway must be in [0, {MAX_SWAY_M}] m, got {sway_m}")


@cache
def process_robot(robot: str = DEFAULT_ROBOT) -> Robot:
    """The robot model of this process, loaded on first use (read-only, shared by episodes).
    Raises InputError for a bad robot name or file."""
    return resolve_robot(robot)


def run_pick(
    scene_arg: str | Scene,
    seed: int,
    planner: str,
    fruits: int | None = None,
    sway_m: float = 0.0,
    rrd_path: Path | None = None,
    log_rate_hz: float = DEFAULT_RATE_HZ,
    planner_options: Mapping[str, Any] | None = None,
    order: str = DEFAULT_ORDER,
    live_url: str | None = None,
    robot: str = DEFAULT_ROBOT,
) -> dict:
    """Run one episode (recorded to `rrd_path` if given) and return its metrics.json dict.
    `planner_options` go to the arm planner (`make_planner`); `live_url` also streams the
    recording to a Rerun viewer/server there (`picksim run --connect/--spawn`); `robot` is a
    built-in robot name or a robot file.

    Raises InputError / SceneError for bad input (unknown scene, start pose in collision)."""
    t0 = time.perf_counter()
    scene = scene_arg if isinstance(scene_arg, Scene) else resolve_scene(scene_arg, seed)
    world = build_world(scene, process_robot(robot))
    check_start(world, world.new_data())
    recorder = None
    if rrd_path is not None or live_url is not None:
        path = None if rrd_path is None else Path(rrd_path)
        recorder = EpisodeRecorder(world, path, rate_hz=log_rate_hz, live_url=live_url)
    episode = PickEpisode(world, planner, seed, recorder, fruits, sway_m, planner_options, order)
    try:
        episode.run()
    finally:
        if recorder is not None:
            recorder.close()
    return episode_metrics(
        episode, float(episode.data.time), time.perf_counter() - t0, episode.exec.tcp_path_m
    )


@dataclass(frozen=True)
class EpisodeSpec:
    """What one evaluation episode is: scene (generator name or scene file), seed, planner,
    fruit cap, sway amplitude; and where/whether to keep its recording."""

    scene: str
    seed: int
    planner: str
    fruits: int | None = None
    sway: float = 0.0
    record: str = "none"
    recordings_dir: str | None = None
    log_rate_hz: float = DEFAULT_RATE_HZ
    oracle: bool = False
    """Also run the reachability oracle on the episode's fruit (`with_oracle`)."""
    order: str = DEFAULT_ORDER
    """The visiting order (`planner.pick.order`)."""
    robot: str = DEFAULT_ROBOT
    """A built-in robot name or a robot file."""

    @property
    def key(self) -> str:
        """Unique, file-name-safe id of the episode within an evaluation."""
        scene = Path(self.scene).stem if self.scene.endswith(".json") else self.scene
        order = "" if self.order == DEFAULT_ORDER else f"__{self.order}"
        robot = "" if self.robot == DEFAULT_ROBOT else f"__{Path(self.robot).stem}"
        return f"{scene}__seed{self.seed}__{self.planner}__sway{self.sway:g}{order}{robot}"


def failed(metrics: dict) -> bool:
    """An episode counts as a failure when a reachable fruit was not picked or the robot
    touched an obstacle (what `--record failures` keeps)."""
    reach = metrics["fruits_reachable"] + metrics.get("fruits_not_attempted", 0)
    picked = metrics["fruits_picked"]
    return picked < reach or metrics["robot_obstacle_contacts"] > 0


def crashed(spec: EpisodeSpec) -> dict:
    """The result of an episode whose worker process died (`run_episode`'s error shape)."""
    why = "the worker process died running this episode (a crash in native code or out of memory)"
    return {"spec": asdict(spec), "key": spec.key, "status": "error", "error": why}


def run_episode(spec: EpisodeSpec) -> dict:
    """Run the episode of `spec`; return {"spec": ..., "status": "ok"|"error", "metrics"|"error"}.

    Never raises for a failing episode: an exception becomes status "error" with its one-line
    message, so one bad episode does not end an evaluation. With record "failures" the
    recording is written and deleted again when the episode did not fail."""
    rrd = None
    if spec.record != "none" and spec.recordings_dir is not None:
        rrd = Path(spec.recordings_dir) / f"{spec.key}.rrd"
        rrd.parent.mkdir(parents=True, exist_ok=True)
    tmp = rrd.with_name(f".{rrd.name}.{os.getpid()}.part") if rrd is not None else None
    base = {"spec": asdict(spec), "key": spec.key}
    try:
        metrics = run_pick(
            spec.scene, spec.seed, spec.planner, spec.fruits, spec.sway, tmp, spec.log_rate_hz,
            order=spec.order,
            robot=spec.robot,
        )  # fmt: skip
        if spec.oracle:
            reach = run_reach(spec.scene, spec.seed, spec.fruits, robot=spec.robot)
            metrics = with_oracle(metrics, reach)
    except Exception as exc:  # reported per episode: the evaluation goes on
        if tmp is not None:
            tmp.unlink(missing_ok=True)
        last = traceback.extract_tb(exc.__traceback__)[-1]
        where = f" ({Path(last.filename).name}:{last.lineno})" if last else ""
        return {**base, "status": "error", "error": f"{type(exc).__name__}: {exc}{where}"}
    recording = None
    if tmp is not None:
        if spec.record == "all" or failed(metrics):
            os.replace(tmp, rrd)
            recording = str(rrd)
        else:
            tmp.unlink(missing_ok=True)
    return {**base, "status": "ok", "metrics": metrics, "recording": recording}


def run_reach(
    scene_arg: str | Scene,
    seed: int,
    fruits: int | None = None,
    max_ik_solves: int = DEFAULT_MAX_IK_SOLVES,
    robot: str = DEFAULT_ROBOT,
) -> dict:
    """The reachability oracle on the ripe fruit an episode with the same fruit cap picks (by
    name, the first `fruits`), from the scene's start pose: the reach.json dict.

    Raises InputError / SceneError for bad input (unknown scene, start pose in collision)."""
    t0 = time.perf_counter()
    scene = scene_arg if isinstance(scene_arg, Scene) else resolve_scene(scene_arg, seed)
    world = build_world(scene, process_robot(robot))
    check_start(world, world.new_data())
    oracle = ReachOracle(process_robot(robot), scene, seed, max_ik_solves=max_ik_solves)
    out = []
    for fruit in ripe_fruit(scene, fruits):
        t = time.perf_counter()
        out.append({**oracle.reach(fruit).as_dict(), "wall_time_s": time.perf_counter() - t})
    wall = time.perf_counter() - t0
    return {
        "scene": scene.name,
        "generator": scene.generator,
        "seed": seed,
        "fruits_cap": fruits,
        "max_ik_solves": max_ik_solves,
        "fruits_total": len(out),
        "fruits_reachable": sum(f["reachable"] for f in out),
        "ik_solves": sum(f["why"]["ik_solves"] for f in out),
        "fruit": out,
        "wall_time_s": wall,
        "oracle_s_per_fruit": sum(f["wall_time_s"] for f in out) / len(out) if out else None,
        "versions": provenance.versions(),
        "host": provenance.host(),
        "git_revision": provenance.git_revision(),
    }


def with_oracle(metrics: dict, reach: dict) -> dict:
    """The episode's metrics with the oracle's verdict: `oracle_reachable` (and its reason when
    unreachable) on each fruit record, and the counts in `oracle`: fruit the oracle can reach,
    those of them the episode found a stance for, and fruit with a stance that the oracle calls
    unreachable (an upper bound: must be 0)."""
    verdict = {f["name"]: f for f in reach["fruit"]}
    fruit = []
    for rec in metrics.get("fruit", []):
        v = verdict.get(rec.get("name"))
        extra = {"oracle_reachable": None if v is None else bool(v["reachable"])}
        if v is not None and not v["reachable"]:
            extra["oracle_reason"] = v["why"].get("reason", "")
        fruit.append({**rec, **extra})
    judged = [f for f in fruit if f["oracle_reachable"] is not None]
    summary = {
        "fruits": len(judged),
        "fruits_reachable": sum(f["oracle_reachable"] for f in judged),
        "stance_found": sum(bool(f.get("reachable")) and f["oracle_reachable"] for f in judged),
        "stance_found_unreachable": sum(
            bool(f.get("reachable")) and not f["oracle_reachable"] for f in judged
        ),
        "picked": sum(bool(f.get("picked")) and f["oracle_reachable"] for f in judged),
        "ik_solves": reach["ik_solves"],
    }
    # the oracle's wall time is a timing (TIMING_KEYS): kept apart from what must repeat
    return {
        **metrics,
        "fruit": fruit,
        "oracle": summary,
        "oracle_wall_time_s": reach["wall_time_s"],
    }
