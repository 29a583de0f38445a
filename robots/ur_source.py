"""Where the UR arms come from: the example-robot-data wheel (data only, installed in cmeel.prefix).

The wheel has no Python module, so its files are found through the installed distribution's own
file list rather than an import. It ships the UR3, UR5 and UR10 URDFs (with STL collision
meshes) and one arm SRDF (`ur5.srdf`), whose disabled pairs name the links every UR arm shares.
"""

from __future__ import annotations

import importlib.metadata
from functools import cache
from pathlib import Path

DISTRIBUTION = "example-robot-data"
UR_MODELS: tuple[str, ...] = ("ur3", "ur5", "ur10")
UR_LINKS: tuple[str, ...] = (
    "base_link",
    "shoulder_link",
    "upper_arm_link",
    "forearm_link",
    "wrist_1_link",
    "wrist_2_link",
    "wrist_3_link",
)
UR_JOINTS: tuple[str, ...] = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
_MESH_FILES = {
    "base_link": "base.stl",
    "shoulder_link": "shoulder.stl",
    "upper_arm_link": "upperarm.stl",
    "forearm_link": "forearm.stl",
    "wrist_1_link": "wrist1.stl",
    "wrist_2_link": "wrist2.stl",
    "wrist_3_link": "wrist3.stl",
}


class RobotDataMissing(RuntimeError):
    """example-robot-data is not installed or lacks the UR files."""


@cache
def share_dir() -> Path:
    """`<site-packages>/cmeel.prefix/share`: the folder `package://` URIs resolve against."""
    try:
        dist = importlib.metadata.distribution(DISTRIBUTION)
    except importlib.metadata.PackageNotFoundError as exc:
        raise RobotDataMissing(
            f"the Python package '{DISTRIBUTION}' is not installed (pip install {DISTRIBUTION})"
        ) from exc
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and parts[0] == "cmeel.prefix":
            share = Path(dist.locate_file(Path(*parts[: parts.index("example-robot-data")])))
            if (share / "example-robot-data" / "robots").is_dir():
                return share
    raise RobotDataMissing(f"'{DISTRIBUTION}' is installed but its robots folder was not found")


def ur_description_dir() -> Path:
    return share_dir() / "example-robot-data" / "robots" / "ur_description"


def ur_urdf(model: str = "ur5") -> Path:
    """The URDF of a UR arm of example-robot-data (`ur3`, `ur5` or `ur10`)."""
    return _existing(ur_description_dir() / "urdf" / f"{_known(model)}_robot.urdf")


def ur_srdf() -> Path:
    """The UR arm SRDF (written for the UR5; its pairs name links every UR arm has)."""
    return _existing(ur_description_dir() / "srdf" / "ur5.srdf")


def ur_collision_mesh(link: str, model: str = "ur5") -> Path:
    """The STL collision mesh of a UR link (vertices are in the link frame, metres)."""
    folder = ur_description_dir() / "meshes" / _known(model) / "collision"
    return _existing(folder / _MESH_FILES[link])


def _known(model: str) -> str:
    if model not in UR_MODELS:
        raise ValueError(f"unknown UR model {model!r} (known: {', '.join(UR_MODELS)})")
    return model


def _existing(path: Path) -> Path:
    if not path.is_file():
        raise RobotDataMissing(f"'{DISTRIBUTION}' lacks {path.name} (expected at {path})")
    return path
