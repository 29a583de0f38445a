"""Which arm stands on the base: the built-in UR3, UR5 and UR10, or any 6-DoF arm from a robot file.

An `ArmDescription` is everything picksim reads about an arm: its URDF (and where `package://`
URIs resolve), the SRDF pairs it disables, the flange the suction tool bolts to, where it is
mounted on the base, its home (folded, driving) and reach (IK seed) poses, limit overrides and
how many planning spheres each link gets. Pinocchio model, MuJoCo spec and sphere model are all
built from it (`pinocchio_model`, `mujoco_builder`, `sphere_model`).

A robot file is JSON:

    {"name": "my-arm",
     "urdf": "arm.urdf",                  # a path (relative to the file) or package://pkg/...
     "package_root": "share",             # package:// root (default: example-robot-data's)
     "srdf": "arm.srdf",                  # optional: its <disable_collisions> pairs
     "flange": "tool0",                   # frame the suction tool mounts on (default tool0)
     "mount": {"xyz": [0.15, 0, 0.6], "rpy": [0, 0, 0]},   # arm base in the mobile_base frame
     "home_q": [6 floats], "reach_q": [6 floats],
     "limits": {"velocity": [6], "acceleration": [6], "effort": [6], "lower": [6], "upper": [6]},
     "sphere_counts": {"link": n, ...},  # optional; default 6 per link
     "drop_geoms": ["ee_link"]}          # optional: URDF geometry name prefixes the tool replaces

Every field but `urdf`, `home_q` and `reach_q` is optional. A bad file raises `RobotFileError`
(a ValueError) with one line naming the problem.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from picksim.robots import parts
from picksim.robots.ur_source import UR_MODELS, share_dir, ur_srdf, ur_urdf

DEFAULT_ROBOT = "ur5"
ARM_DOF = 6
DEFAULT_SPHERES_PER_LINK = 6
UR_HOME_Q = (0.0, -2.2, 2.3, -1.67, -1.5708, 0.0)
"""The folded arm pose a UR arm starts and drives in: tool over the base, inside its footprint."""
UR_REACH_Q = (-0.22, -1.24, 1.73, -3.63, -1.35, 0.0)
"""An open-elbow UR pose reaching ahead of the base, cup forward (the UR5's 0.85 m at 1 m
height): an IK seed that converges to open-elbow solutions (from the folded home pose, IK tends
to stay folded and run the forearm into the shoulder)."""
UR_ACCELERATION = (10.0, 10.0, 10.0, 12.0, 12.0, 12.0)
"""rad/s^2; the URDFs have none. Universal Robots' MoveIt configuration (ur_moveit_config
joint_limits.yaml) gives 5 for every joint and says why: the robot has no acceleration limits,
only torque limits, and 5 was "chosen conservatively"; higher values may suit an application.
picksim used 5 (wrists 6) until issue 13 and now twice that, checked in MuJoCo against the
torque limits the servos carry (`forcerange` = the URDF's effort): orchard seed 0, 16 picks,
peak |force| / effort per joint (pan, lift, elbow, wrist 1-3) 0.32, 0.51, 0.90, 0.44, 0.52,
0.13 against 0.23, 0.51, 0.90, 0.44, 0.51, 0.07 at the old limits (the elbow's and the lift's
peaks come from the stem pull, not from accelerating), largest tracking error 12.7 mrad (12.1
before; tube 50); arm-only cycle 5.50 -> 4.65 s (`/tmp` script hooking `mj_step`, issue 13's
note)."""
UR_SPHERE_COUNTS: dict[str, int] = {
    "base_link": 5,  # a flat disc: spheres are loose on it whatever their number
    "shoulder_link": 5,
    "upper_arm_link": 8,
    "forearm_link": 8,
    "wrist_1_link": 4,
    "wrist_2_link": 4,
    "wrist_3_link": 3,
}
"""Spheres asked for per UR link, chosen from a sweep of counts on the UR5 (more stopped paying
in union volume); a sphere left without cells is dropped, so a link may end up with fewer."""
LIMIT_KEYS = ("velocity", "acceleration", "effort", "lower", "upper")


class RobotFileError(ValueError):
    """A robot file or robot name that cannot be used (one line, names the problem)."""


@dataclass(frozen=True)
class ArmDescription:
    """One 6-DoF arm and how it sits on the base (see the module docstring)."""

    name: str
    urdf: Path
    package_dirs: tuple[Path, ...]
    home_q: tuple[float, ...]
    reach_q: tuple[float, ...]
    srdf: Path | None = None
    flange: str = "tool0"
    mount_xyz: tuple[float, float, float] = parts.ARM_MOUNT
    mount_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)
    limits: dict[str, tuple[float, ...]] = field(default_factory=dict)
    sphere_counts: dict[str, int] = field(default_factory=dict)
    drop_geoms: tuple[str, ...] = ("ee_link",)
    source: str = "built-in"
    """"built-in", or the robot file's path."""

    def spheres_for(self, link: str) -> int:
        """Spheres asked for on `link`."""
        return self.sphere_counts.get(link, DEFAULT_SPHERES_PER_LINK)


def builtin_arm(model: str) -> ArmDescription:
    """The UR3, UR5 or UR10 of example-robot-data on picksim's base."""
    return ArmDescription(
        name=model,
        urdf=ur_urdf(model),
        package_dirs=(share_dir(),),
        home_q=UR_HOME_Q,
        reach_q=UR_REACH_Q,
        srdf=ur_srdf(),
        limits={"acceleration": UR_ACCELERATION},
        sphere_counts=dict(UR_SPHERE_COUNTS),
    )


def builtin_names() -> tuple[str, ...]:
    return UR_MODELS


def resolve_arm(name_or_file: str | Path) -> ArmDescription:
    """A built-in name (`ur3`, `ur5`, `ur10`) or a robot file (.json)."""
    text = str(name_or_file)
    if text in UR_MODELS:
        return builtin_arm(text)
    if not text.endswith(".json"):
        known = ", ".join(UR_MODELS)
        raise RobotFileError(f"unknown robot {text!r} (built in: {known}; or a robot .json file)")
    return load_arm_file(Path(text))


def load_arm_file(path: Path) -> ArmDescription:
    """Parse and check a robot file; paths in it are relative to the file's folder."""
    try:
        doc = json.loads(path.read_text())
    except FileNotFoundError as exc:
        raise RobotFileError(f"robot file {path} not found") from exc
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RobotFileError(f"robot file {path}: not readable JSON ({exc})") from exc
    if not isinstance(doc, dict):
        raise RobotFileError(f"robot file {path}: expected a JSON object")
    known = {"name", "urdf", "package_root", "srdf", "flange", "mount", "home_q", "reach_q",
             "limits", "sphere_counts", "drop_geoms"}  # fmt: skip
    unknown = sorted(set(doc) - known)
    if unknown:
        raise RobotFileError(f"robot file {path}: unknown field(s) {', '.join(unknown)}")
    folder = path.resolve().parent
    root = Path(doc["package_root"]) if "package_root" in doc else share_dir()
    root = root if root.is_absolute() else folder / root
    if "urdf" not in doc:
        raise RobotFileError(f"robot file {path}: missing field 'urdf'")
    urdf = _file(doc["urdf"], folder, root, path, "urdf")
    srdf = _file(doc["srdf"], folder, root, path, "srdf") if "srdf" in doc else None
    mount = doc.get("mount", {})
    if not isinstance(mount, dict) or set(mount) - {"xyz", "rpy"}:
        raise RobotFileError(f"robot file {path}: 'mount' must be {{'xyz': [3], 'rpy': [3]}}")
    limits = doc.get("limits", {})
    if not isinstance(limits, dict) or set(limits) - set(LIMIT_KEYS):
        raise RobotFileError(f"robot file {path}: 'limits' keys must be among {LIMIT_KEYS}")
    limit_values = {k: _vector(limits, k, ARM_DOF, path) for k in limits}
    for key in ("velocity", "acceleration", "effort"):
        if key in limit_values and min(limit_values[key]) <= 0:
            raise RobotFileError(f"robot file {path}: limits.{key} must be > 0")
    if "lower" in limit_values and "upper" in limit_values:
        if any(lo >= hi for lo, hi in zip(limit_values["lower"], limit_values["upper"])):
            raise RobotFileError(f"robot file {path}: limits.lower must be below limits.upper")
    counts = doc.get("sphere_counts", {})
    if not isinstance(counts, dict) or not all(
        isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= 32 for v in counts.values()
    ):
        raise RobotFileError(f"robot file {path}: 'sphere_counts' must map links to 1..32")
    drop = doc.get("drop_geoms", ["ee_link"])
    if not isinstance(drop, list) or not all(isinstance(d, str) for d in drop):
        raise RobotFileError(f"robot file {path}: 'drop_geoms' must be a list of names")
    return ArmDescription(
        name=_name(doc.get("name", path.stem), path),
        urdf=urdf,
        package_dirs=(root,),
        home_q=_vector(doc, "home_q", ARM_DOF, path),
        reach_q=_vector(doc, "reach_q", ARM_DOF, path),
        srdf=srdf,
        flange=_name(doc.get("flange", "tool0"), path),
        mount_xyz=_vector(mount, "xyz", 3, path, parts.ARM_MOUNT),  # type: ignore[arg-type]
        mount_rpy=_vector(mount, "rpy", 3, path, (0.0, 0.0, 0.0)),  # type: ignore[arg-type]
        limits=limit_values,
        sphere_counts=dict(counts),
        drop_geoms=tuple(drop),
        source=str(path),
    )


def _name(value: Any, path: Path) -> str:
    if not isinstance(value, str) or not value or not value.replace("-", "_").isidentifier():
        raise RobotFileError(f"robot file {path}: bad name {value!r} (letters, digits, _ or -)")
    return value


def _file(value: Any, folder: Path, root: Path, path: Path, what: str) -> Path:
    if not isinstance(value, str):
        raise RobotFileError(f"robot file {path}: '{what}' must be a path string")
    if value.startswith("package://"):
        target = root / value.removeprefix("package://")
    else:
        target = Path(value) if Path(value).is_absolute() else folder / value
    if not target.is_file():
        raise RobotFileError(f"robot file {path}: {what} {value!r} not found (looked at {target})")
    return target


def _vector(doc: dict, key: str, n: int, path: Path, default: tuple | None = None) -> tuple:
    if key not in doc:
        if default is None:
            raise RobotFileError(f"robot file {path}: missing field {key!r} ({n} numbers)")
        return default
    value = doc[key]
    ok = isinstance(value, list) and len(value) == n
    ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
    if not ok or not all(math.isfinite(v) for v in value):
        raise RobotFileError(f"robot file {path}: {key!r} must be {n} finite numbers")
    return tuple(float(v) for v in value)
