"""The robot as the sphere checkers see it: kinematic chain, spheres, and the link pairs left out.

Two sources: a URDF whose collision geometry is spheres (plus an SRDF and pairs the user names,
e.g. MotionBenchMaker's UR5), or picksim's own `Robot` with its per-link sphere model. Self pairs
are then every pair of links on different joints except the excluded ones.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from picksim.planner.collision.bounded_cache import BoundedCache
from picksim.planner.collision.sphere_kinematics import (
    Chain,
    Spheres,
    chain_from_model,
    spheres_from_geometry,
    spheres_from_links,
)
from picksim.robots.robot import Robot
from picksim.robots.srdf import disabled_collision_pairs

if TYPE_CHECKING:
    from picksim.robots.sphere_model import SphereModel

LinkSpheres = Mapping[str, tuple[np.ndarray, np.ndarray]]
"""Link (BODY frame) name -> (centres (k, 3) in that frame, radii (k,))."""


@dataclass(frozen=True)
class SphereRobot:
    model: pin.Model
    chain: Chain
    spheres: Spheres
    excluded: frozenset[frozenset[str]]
    """Link pairs never checked against each other."""


def load_sphere_urdf(urdf_path: str | Path) -> tuple[pin.Model, pin.GeometryModel]:
    """Pinocchio model and COLLISION geometry of a URDF; ValueError with one line if unusable."""
    path = Path(urdf_path)
    if not path.is_file():
        raise ValueError(f"URDF not found: {path}")
    try:
        model = pin.buildModelFromUrdf(str(path))
        geom_model = pin.buildGeomFromUrdf(model, str(path), pin.COLLISION)
    except (RuntimeError, ValueError) as err:
        raise ValueError(f"cannot read URDF {path}: {str(err).splitlines()[0]}") from None
    return model, geom_model


def excluded_link_pairs(
    model: pin.Model, srdf_path: str | Path | None, ignore_pairs: Sequence[tuple[str, str]]
) -> set[frozenset[str]]:
    """The SRDF's disabled pairs plus `ignore_pairs` (whose links must be frames of `model`)."""
    excluded: set[frozenset[str]] = set()
    if srdf_path is not None:
        if not Path(srdf_path).is_file():
            raise ValueError(f"SRDF not found: {srdf_path}")
        excluded |= {frozenset(p) for p in disabled_collision_pairs(srdf_path)}
    frames = {f.name for f in model.frames}
    for pair in ignore_pairs:
        unknown = [name for name in pair if name not in frames]
        if len(pair) != 2 or unknown:
            raise ValueError(f"ignore pair {pair}: {unknown or 'need two links'} not in the model")
        excluded.add(frozenset(pair))
    return excluded


def adjacent_links(model: pin.Model, link_names: Sequence[str]) -> list[tuple[str, str]]:
    """(parent, child) pairs of `link_names`: the parent is the child's nearest ancestor BODY
    frame that is also in `link_names` (intermediate frames without spheres are skipped)."""
    chosen = set(link_names)
    pairs = []
    for name in link_names:
        fid = model.frames[model.getFrameId(name, pin.BODY)].parentFrame
        while fid > 0:
            frame = model.frames[fid]
            if frame.type == pin.BODY and frame.name in chosen:
                pairs.append((frame.name, name))
                break
            fid = frame.parentFrame
    return pairs


def sphere_robot_from_urdf(
    urdf_path: str | Path,
    srdf_path: str | Path | None = None,
    ignore_pairs: Sequence[tuple[str, str]] = (),
) -> SphereRobot:
    """All joints active; excluded = the SRDF's disabled pairs and `ignore_pairs`."""
    model, geom_model = load_sphere_urdf(urdf_path)
    excluded = excluded_link_pairs(model, srdf_path, ignore_pairs)
    spheres = spheres_from_geometry(model, geom_model)
    return SphereRobot(model, chain_from_model(model), spheres, frozenset(excluded))


def active_joint_names(model: pin.Model, active: Sequence[str | int] | None) -> list[str]:
    """Joint names from names or indices into the configuration (default: every joint)."""
    names = list(model.names[1:])
    if active is None:
        return names
    out = []
    for a in active:
        if isinstance(a, str):
            out.append(a)
        elif 0 <= int(a) < len(names):
            out.append(names[int(a)])
        else:
            raise ValueError(f"active joint index {a} is outside 0..{len(names) - 1}")
    return out


def sphere_robot_from_links(
    model: pin.Model,
    links: LinkSpheres,
    disabled_pairs: Sequence[tuple[str, str]],
    active_joints: Sequence[str | int] | None = None,
    fixed_q: np.ndarray | None = None,
) -> SphereRobot:
    """A Pinocchio model with spheres given per link; excluded = `disabled_pairs` and every
    parent/child pair of sphere-carrying links. Inactive joints stay at `fixed_q` (nq,)."""
    spheres, adjacent = _link_spheres(model, links)
    chain = chain_from_model(model, active_joint_names(model, active_joints), fixed_q)
    excluded = frozenset(frozenset(p) for p in (*disabled_pairs, *adjacent))
    return SphereRobot(model, chain, spheres, excluded)


_LINK_SPHERES: BoundedCache[tuple[Spheres, list[tuple[str, str]]]] = BoundedCache(256)


def _link_spheres(model: pin.Model, links: LinkSpheres) -> tuple[Spheres, list[tuple[str, str]]]:
    """`spheres_from_links` and the `adjacent_links` of its links, memoised by the model and
    the links' content (the pick planner builds checkers of the same few sphere sets at every
    base pose it tries)."""
    table = [(k, np.asarray(c, float), np.asarray(r, float)) for k, (c, r) in links.items()]
    key = (model, *((k, c.shape, c.tobytes(), r.shape, r.tobytes()) for k, c, r in table))

    def build() -> tuple[Spheres, list[tuple[str, str]]]:
        spheres = spheres_from_links(model, links)
        return spheres, adjacent_links(model, spheres.link_names)

    return _LINK_SPHERES.get(key, build)


def link_table(sphere_model: SphereModel | LinkSpheres) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Link -> (centres, radii) from a `robots.sphere_model.SphereModel` (`links`, `centers`,
    `radii`) or from a mapping of (centres, radii) pairs."""
    if isinstance(sphere_model, Mapping):
        items = sphere_model.items()
    else:
        items = ((k, (sphere_model.centers[k], sphere_model.radii[k])) for k in sphere_model.links)
    return {k: (np.asarray(c, dtype=float), np.asarray(r, dtype=float)) for k, (c, r) in items}


def sphere_robot_from_robot(
    robot: Robot,
    sphere_model: SphereModel | LinkSpheres,
    active_joints: Sequence[str | int] | None = None,
    base_q: np.ndarray | None = None,
) -> SphereRobot:
    """picksim's robot: `active_joints` (names or configuration indices; default all nine)
    are planned over, the others held at `base_q` (default: base at the origin, arm at home)."""
    return sphere_robot_from_links(
        robot.model,
        link_table(sphere_model),
        robot.disabled_pairs,
        active_joints,
        held_configuration(robot, base_q),
    )


def held_configuration(robot: Robot, base_q: np.ndarray | None) -> np.ndarray:
    """Where the joints that are not planned over stay: `base_q`, or base at the origin with
    the arm at home."""
    return robot.configuration(0.0, 0.0, 0.0) if base_q is None else np.asarray(base_q, float)
