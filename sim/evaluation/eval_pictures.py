"""Pictures for report.md, written next to it: each scene evaluated (its first seed, robot at
the start pose) and, per failure reason, one snapshot of the moment a fruit failed for it.

A snapshot is the robot's joint positions and the fruit poses as the episode's recording logged
them at the failure (`failure_moment`), put into the scene's model and rendered: no episode is
simulated again, so a reason whose episodes kept no recording (`--record none`, or a failure
that `--record failures` does not keep) gets a line saying so instead. A few renders in all:
one per scene and one per reason. Without OpenGL the report gets a line saying the pictures
were skipped and why, and is written all the same.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from picksim.sim.evaluation.episode_job import process_robot
from picksim.sim.evaluation.eval_report import reason_class
from picksim.sim.evaluation.failure_moment import FailureMoment, failure_moment
from picksim.sim.recording.recording_reader import Recording
from picksim.sim.render.gl import RenderUnavailable
from picksim.sim.render.pictures import scene_picture
from picksim.sim.render.png import write_png
from picksim.sim.render.renderer import WorldRenderer
from picksim.sim.render.views import DEFAULT_VIEWS, ROBOT_HEIGHT_M, closeup
from picksim.sim.scene_source import resolve_scene
from picksim.sim.world import World, build_world

SCENE_VIEW_PX = (320, 240)
"""Width, height of each view of a scene picture (three views side by side)."""
SNAPSHOT_PX = (480, 360)
SNAPSHOT_SIDES_DEG = (-90.0, -45.0, 0.0, 45.0, 90.0)
"""Headings a snapshot may look along, relative to the line from the base to the tool."""
MAX_SNAPSHOTS = 8
"""At most this many failure reasons get a snapshot (a few renders, not one per episode)."""
NO_RECORDING = (
    "no recording of an episode with this failure was kept (`--record failures` keeps the "
    "episodes that miss a reachable fruit or touch an obstacle; `--record all` keeps every one)"
)


@dataclass
class ReportPictures:
    """Markdown lines for the report: the scene pictures' section and the failure snapshots
    (under the failure reasons)."""

    scenes: list[str] = field(default_factory=list)
    failures: list[str] = field(default_factory=list)


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:40] or "reason"


def _scene_file_stem(scene: str) -> str:
    return _slug(Path(scene).stem if scene.endswith(".json") else scene)


def _world(row: dict, seed: int) -> World:
    """The episode's scene with its robot (the default one for rows without a robot column)."""
    robot = process_robot(row["robot"]) if row.get("robot") else process_robot()
    return build_world(resolve_scene(row["scene"], seed), robot)


def _scenes(rows: list[dict], out_dir: Path) -> list[str]:
    first: dict[str, dict] = {}
    for r in rows:
        if r["scene"] not in first or int(r["seed"]) < int(first[r["scene"]]["seed"]):
            first[r["scene"]] = r
    lines = [
        f"Each scene at its first seed, the robot at its start pose ({', '.join(DEFAULT_VIEWS)})."
    ]
    for scene, row in first.items():
        seed = int(row["seed"])
        name = f"scene_{_scene_file_stem(scene)}_seed{seed}.png"
        try:
            world = _world(row, seed)
            write_png(out_dir / name, scene_picture(world, *SCENE_VIEW_PX))
        except RenderUnavailable:
            raise
        except Exception as exc:  # a picture is optional: the report goes on
            lines += ["", f"- {scene} seed {seed}: no picture ({_one_line(exc)})"]
            continue
        lines += ["", f"![{scene} seed {seed}]({name})"]
    return lines


def _one_line(exc: BaseException) -> str:
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}" if text else type(exc).__name__


def _recording_path(row: dict, out_dir: Path) -> Path | None:
    if not row.get("recording"):
        return None
    path = Path(row["recording"])
    if not path.is_file():  # the evaluation ran from another working directory
        path = out_dir / "recordings" / path.name
    return path if path.is_file() else None


def snapshot_qpos(world: World, moment: FailureMoment) -> np.ndarray:
    """The world's full qpos at the moment: start state, then the logged joints and fruit."""
    qpos = world.new_data().qpos.copy()
    qpos[world.qpos_adr] = moment.q
    for name, (pos, quat) in moment.fruit.items():
        adr = int(world.model.joint(f"fruit/{name}").qposadr[0])
        qpos[adr : adr + 3] = pos
        qpos[adr + 3 : adr + 7] = quat / np.linalg.norm(quat)
    return qpos


def render_snapshot(world: World, moment: FailureMoment, path: Path, fruit: str) -> None:
    """A close-up of the robot in the logged state, centred between its base and its tool,
    from the side (of a few around the line from base to tool) that shows the most of the robot
    and of `fruit` (segmentation pixels; the fruit's count five times)."""
    bodies = world.model.geom_bodyid
    robot_geoms = [g for g in range(world.model.ngeom) if bodies[g] in world.robot_body_ids]
    fruit_geom = world.model.geom(f"fruit/{fruit}").id
    with WorldRenderer(world, *SNAPSHOT_PX) as r:
        r.pose(snapshot_qpos(world, moment))
        base = r.data.qpos[world.qpos_adr[:3]]
        tcp = r.data.site_xpos[world.tcp_site]
        focus = tuple((tcp + np.array([base[0], base[1], ROBOT_HEIGHT_M * 0.7])) / 2)
        heading = math.degrees(math.atan2(tcp[1] - base[1], tcp[0] - base[0]))
        best, best_score = None, -1.0
        for side in SNAPSHOT_SIDES_DEG:
            view = closeup(focus, heading + side)
            seg = r.segment(view)
            score = np.isin(seg, robot_geoms).sum() + 5.0 * (seg == fruit_geom).sum()
            if score > best_score:
                best, best_score = view, score
        image = r.render(best, f"t = {moment.time_s:.2f} s")
    write_png(path, image)


def _failures(rows: list[dict], out_dir: Path) -> list[str]:
    """One snapshot per reason class, from the first episode (table order) with a recording
    that logged a fruit failing for it."""
    done: dict[str, str] = {}
    missing: dict[str, str] = {}
    for r in rows:
        if r["status"] != "ok":
            why = "episode errors keep no recording"
            missing.setdefault("episode error: " + r["error"].split(":")[0], why)
            continue
        path = _recording_path(r, out_dir)
        rec = None
        for f in json.loads(r.get("fruit") or "[]"):
            cls = reason_class(f.get("reason", "")) if not f.get("picked", True) else None
            if cls is None or cls in done:
                continue
            if path is None or len(done) >= MAX_SNAPSHOTS:
                missing.setdefault(cls, NO_RECORDING if path is None else "snapshot cap reached")
                continue
            try:
                rec = rec or Recording(path)
                world = _world(r, int(r["seed"]))
                names = [fr.name for fr in world.scene.fruit]
                moment = failure_moment(rec, f, list(world.robot.joint_names), names)
                if moment is None:
                    missing.setdefault(cls, "the recording does not log this failure")
                    continue
                name = f"failure_{len(done) + 1:02d}_{_slug(cls)}.png"
                render_snapshot(world, moment, out_dir / name, f["name"])
            except RenderUnavailable:
                raise
            except Exception as exc:  # a picture is optional: the report goes on
                missing[cls] = f"no snapshot ({_one_line(exc)})"
                continue
            missing.pop(cls, None)
            done[cls] = (
                f"**{cls}**: {r['scene']} seed {r['seed']}, {r['planner']}, fruit {f['name']} "
                f"at t = {moment.time_s:.2f} s (joints as logged at {moment.sample_time_s:.2f} s)"
                f"\n\n![{cls}]({name})"
            )
    lines = [
        "One snapshot per failure reason: the robot's joints and the fruit as the episode's "
        "recording logged them when the first fruit (in table order) failed for that reason "
        "(for a touch: its first contact).",
    ]
    for text in done.values():
        lines += ["", text]
    if missing:
        lines.append("")
        lines += [f"- {cls}: {why}" for cls, why in sorted(missing.items())]
    return lines if done or missing else []


def write_pictures(rows: list[dict], out_dir: Path) -> ReportPictures:
    """Render the report's pictures into `out_dir`; never raises for a picture that cannot be
    made (the reason goes into the returned lines)."""
    out_dir = Path(out_dir)
    pictures = ReportPictures()
    try:
        pictures.scenes = _scenes(rows, out_dir)
    except RenderUnavailable as exc:
        pictures.scenes = [f"Pictures skipped: {str(exc).rstrip('.')}."]
        return pictures
    except Exception as exc:  # a picture is optional: the report goes on
        pictures.scenes = [f"Pictures skipped: {_one_line(exc)}."]
    try:
        pictures.failures = _failures(rows, out_dir)
    except RenderUnavailable as exc:
        pictures.failures = [f"Snapshots skipped: {str(exc).rstrip('.')}."]
    except Exception as exc:
        pictures.failures = [f"Snapshots skipped: {_one_line(exc)}."]
    return pictures
