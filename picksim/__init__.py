"""picksim: a mobile manipulator (planar base + UR5 + suction cup) picking fruit in MuJoCo.

The public API for scripted use; everything else is internal and may change. The four
subpackages are `picksim.scenes` (the world as data) <- `picksim.robots` (models, IK) <-
`picksim.planner` (grid and arm planning, one pick) <- `picksim.sim` (MuJoCo episodes,
recordings, evaluation, the command line); each imports only those to its left.

    import picksim

    scene = picksim.generate_scene("orchard", seed=3)      # or picksim.load_scene("my.json")
    result = picksim.run_episode(scene, seed=3, planner="de-astar", fruits=4,
                                 planner_options={"tighten_rounds": 5},
                                 recording="out/orchard3.rrd")
    print(result.metrics["fruits_picked"], "of", result.metrics["fruits_total"])
    rec = picksim.read_recording(result.recording)          # entities by path

Heavy dependencies (MuJoCo, Pinocchio, Rerun) load on first use, not on `import picksim`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from picksim.scenes import GENERATORS, Scene, load_scene, save_scene
from picksim.scenes import generate as _generate

if TYPE_CHECKING:
    from picksim.sim.recording.recording_reader import Recording

__all__ = [
    "DEFAULT_PLANNER",
    "GENERATORS",
    "EpisodeResult",
    "Scene",
    "generate_scene",
    "load_scene",
    "planners",
    "read_recording",
    "run_episode",
    "save_scene",
]

DEFAULT_PLANNER = "de-astar"


def generate_scene(generator: str, seed: int = 0) -> Scene:
    """A scene from one of `GENERATORS` ("orchard", "trellis", "shelf", ...), seeded."""
    return _generate(generator, seed)


def planners() -> list[str]:
    """The arm planners an episode can use, by name: built-ins, then plugins
    (`picksim.planner.registry`)."""
    from picksim.planner.registry import planner_names

    return planner_names()


@dataclass(frozen=True)
class EpisodeResult:
    """One episode: its metrics (the `metrics.json` of `picksim run`) and recording path."""

    metrics: dict[str, Any]
    recording: Path | None


def run_episode(
    scene: Scene | str,
    seed: int = 0,
    planner: str = DEFAULT_PLANNER,
    planner_options: Mapping[str, Any] | None = None,
    fruits: int | None = None,
    sway_m: float = 0.0,
    recording: str | Path | None = None,
    order: str | None = None,
    robot: str = "ur5",
) -> EpisodeResult:
    """Run one picking episode in MuJoCo: every ripe fruit (or the first `fruits` by name) is
    tried; the same arguments give the same metrics. `scene` is a Scene, a generator name or
    a scene .json path; `planner_options` go to the arm planner (e.g. {"step": 0.2});
    `order` is the visiting order (planner.pick.order: "nearest", "two-opt", "de", "exact";
    default exact); `robot` is a built-in robot (`ur3`, `ur5`, `ur10`) or a robot .json file.
    Bad input (unknown planner or option, a start pose in collision, a bad scene) raises
    picksim.sim.errors.InputError, SceneError or ValueError, with a one-line message."""
    from picksim.planner.pick.order_names import DEFAULT_ORDER
    from picksim.sim.evaluation.episode_job import check_episode_args, run_pick

    order = order or DEFAULT_ORDER
    check_episode_args(planner, fruits, sway_m, order)
    path = None if recording is None else Path(recording)
    if path is not None:
        path.parent.mkdir(parents=True, exist_ok=True)
    metrics = run_pick(scene, seed, planner, fruits, sway_m, path,
                       planner_options=planner_options, order=order, robot=robot)  # fmt: skip
    return EpisodeResult(metrics, path)


def read_recording(path: str | Path) -> Recording:
    """An episode's `.rrd` read back: `Recording.entities` maps entity paths to their data."""
    from picksim.sim.recording.recording_reader import Recording

    return Recording(path)
