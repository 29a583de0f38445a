"""The collision meshes of an arm's links, as its URDF places them: what the sphere fit covers.

Each link's meshes are read from the URDF through Pinocchio (the same parse the robot model
uses), with their placement in the link's frame and their scale, so a URDF whose collision
origins are not the identity is fitted where MuJoCo and Pinocchio put it.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import NamedTuple

import numpy as np
import pinocchio as pin

from picksim.robots.arm_description import ArmDescription


class LinkMesh(NamedTuple):
    """One collision mesh of a link: file, 4x4 placement in the link frame, per-axis scale."""

    path: Path
    placement: np.ndarray
    scale: np.ndarray

    def is_identity(self) -> bool:
        return bool(np.allclose(self.placement, np.eye(4)) and np.allclose(self.scale, 1.0))


@cache
def _arm_link_meshes(urdf: Path, package_dirs: tuple[Path, ...], drop: tuple[str, ...]):
    model = pin.buildModelFromUrdf(str(urdf))
    dirs = [str(d) for d in package_dirs]
    geoms = pin.buildGeomFromUrdf(model, str(urdf), pin.COLLISION, package_dirs=dirs)
    out: dict[str, list[LinkMesh]] = {}
    for obj in geoms.geometryObjects:
        if obj.name.startswith(drop) or not obj.meshPath:
            continue
        frame = model.frames[obj.parentFrame]
        local = frame.placement.inverse() * obj.placement
        mesh = LinkMesh(Path(obj.meshPath), local.homogeneous.copy(), np.array(obj.meshScale))
        out.setdefault(frame.name, []).append(mesh)
    return {link: tuple(meshes) for link, meshes in out.items()}


def arm_link_meshes(arm: ArmDescription) -> dict[str, tuple[LinkMesh, ...]]:
    """Link name -> its collision meshes, in URDF order (links without a mesh are absent)."""
    return _arm_link_meshes(arm.urdf, arm.package_dirs, arm.drop_geoms)
