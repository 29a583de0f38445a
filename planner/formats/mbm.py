"""MotionBenchMaker problems (as converted in `../shared/benchmarks/mbm/`) as picksim data.

A scenario file holds problems with a start, a goal and their own obstacles (boxes with half
extents, cylinders with FULL `length`, spheres), all in the URDF root frame. Obstacles become
`scenes.model.Primitive`s, so every checker reads them the same way as scene obstacles.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from picksim.scenes.model import Primitive


@dataclass(frozen=True)
class MbmProblem:
    """One query: joint-space start and goal among this problem's obstacles."""

    scenario: str
    index: int
    start: np.ndarray
    goal: np.ndarray
    obstacles: tuple[Primitive, ...]


@dataclass(frozen=True)
class MbmScenario:
    name: str
    joints: tuple[str, ...]
    problems: tuple[MbmProblem, ...]


def _primitive(raw: dict, where: str) -> Primitive:
    kind, name = raw.get("type"), raw.get("name", "?")
    if kind == "box":
        size = tuple(raw["half_extents"])
    elif kind == "cylinder":
        size = (raw["radius"], 0.5 * raw["length"])
    elif kind == "sphere":
        size = (raw["radius"],)
    else:
        raise ValueError(f"{where}: obstacle {name!r} has unknown type {kind!r}")
    return Primitive(
        name=name,
        shape=kind,
        size=tuple(float(v) for v in size),
        pos=tuple(float(v) for v in raw["position"]),
        quat=tuple(float(v) for v in raw.get("quat_wxyz", (1.0, 0.0, 0.0, 0.0))),
        kind="shelf",  # furniture (tables, shelves, boxes); checkers treat all kinds alike
    )


def load_scenario(path: str | Path) -> MbmScenario:
    """Read one scenario JSON; ValueError (one line, naming the file) if it is malformed."""
    path = Path(path)
    try:
        data = json.loads(path.read_text())
        name, joints = data["scenario"], tuple(data["joints"])
        problems = []
        for raw in data["problems"]:
            where = f"{path.name} problem {raw.get('index')}"
            start, goal = (np.asarray(raw[k], dtype=float) for k in ("start", "goal"))
            if start.shape != (len(joints),) or goal.shape != (len(joints),):
                raise ValueError(f"{where}: start and goal need {len(joints)} values")
            obstacles = tuple(_primitive(o, where) for o in raw["obstacles"])
            problems.append(MbmProblem(name, int(raw["index"]), start, goal, obstacles))
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as err:
        raise ValueError(f"cannot read MBM scenario {path}: {type(err).__name__} {err}") from None
    return MbmScenario(name, joints, tuple(problems))


def load_validity(path: str | Path) -> dict[str, tuple[int, ...]]:
    """Scenario name -> indices of the problems whose start and goal are collision-free."""
    data = json.loads(Path(path).read_text())
    return {name: tuple(entry["valid"]) for name, entry in data["scenarios"].items()}
