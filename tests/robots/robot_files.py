"""Robot files the tests share: one with the built-in UR10's inputs, changed as a test asks."""

from __future__ import annotations

import json
from pathlib import Path

from picksim.robots.arm_description import (
    UR_ACCELERATION,
    UR_HOME_Q,
    UR_REACH_Q,
    UR_SPHERE_COUNTS,
)

UR_DIR = "package://example-robot-data/robots/ur_description"


def ur10_file(tmp_path: Path, **changes) -> Path:
    doc = {
        "name": "my-ur10",
        "urdf": f"{UR_DIR}/urdf/ur10_robot.urdf",
        "srdf": f"{UR_DIR}/srdf/ur5.srdf",
        "home_q": list(UR_HOME_Q),
        "reach_q": list(UR_REACH_Q),
        "limits": {"acceleration": list(UR_ACCELERATION)},
        "sphere_counts": dict(UR_SPHERE_COUNTS),
    }
    doc.update(changes)
    doc = {k: v for k, v in doc.items() if v is not None}
    path = tmp_path / "my_ur10.json"
    path.write_text(json.dumps(doc))
    return path
