"""Where the camera stands: named viewpoints placed from the scene's floor bounds, the height of
what stands on it and the robot's base pose, so that every scene (a 5 m shelf room or a 20 m
mountain) is framed the same way without hard-coded coordinates.

- `overview`: from behind and to the right of the robot, 35 degrees down, the whole scene;
- `side`: from the robot's right, nearly level, the whole scene;
- `top`: straight down, +y up in the picture, the whole scene;
- `robot`: a close-up of the robot (or of a given focus point, e.g. its tool at a failure).
The whole-scene views stand back just as far as needed for the box around what is on the
floor (`content_box`) to fit the picture.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from picksim.scenes.model import Scene

VIEWS: tuple[str, ...] = ("overview", "side", "top", "robot")
DEFAULT_VIEWS: tuple[str, ...] = ("overview", "side", "top")
ROBOT_HEIGHT_M = 1.0
"""About the height of the arm at home: what a close-up centres on above the base."""
ROBOT_RADIUS_M = 0.6
"""About the half width of the base with its bin, m."""
CLOSEUP_DISTANCE_M = 3.2
MARGIN = 1.05
"""Whole-floor views stand this much further back than the tightest fit."""
_ANGLES = {"overview": (35.0, -35.0), "side": (90.0, -12.0), "top": (None, -90.0)}
"""View -> (azimuth relative to the robot's yaw, or None: +y up; elevation), degrees."""


@dataclass(frozen=True)
class Viewpoint:
    """A free camera in MuJoCo's `mjvCamera` terms: what it looks at, from how far, and from
    which direction (azimuth: the heading it looks along; elevation < 0: looking down)."""

    name: str
    lookat: tuple[float, float, float]
    distance: float
    azimuth_deg: float
    elevation_deg: float


def closeup(focus: tuple[float, float, float], azimuth_deg: float) -> Viewpoint:
    """The `robot` view: 25 degrees down onto `focus`, looking along `azimuth_deg`."""
    return Viewpoint("robot", tuple(float(v) for v in focus), CLOSEUP_DISTANCE_M, azimuth_deg,
                     -25.0)  # fmt: skip


def content_box(scene: Scene) -> tuple[np.ndarray, np.ndarray]:
    """Lowest and highest corner of what a whole-floor view shows: everything on the floor
    (obstacles, fruit, bins, terrain, goal, the robot at its start), kept within the floor
    bounds (plus half a metre), from the lowest ground to the top of the tallest thing."""
    f, b = scene.floor, scene.base_start
    r = ROBOT_RADIUS_M
    lo = [np.array([b.x - r, b.y - r, 0.0])]
    hi = [np.array([b.x + r, b.y + r, ROBOT_HEIGHT_M])]
    for p in scene.primitives:
        lo.append(np.asarray(p.pos) - max(p.size))
        hi.append(np.asarray(p.pos) + max(p.size))
    for fr in scene.fruit:
        lo.append(np.asarray(fr.pos) - fr.radius)
        hi.append(np.asarray(fr.pos) + fr.radius)
    for bn in scene.bins:
        lo.append(np.asarray(bn.pos) - bn.half_extents)
        hi.append(np.asarray(bn.pos) + bn.half_extents)
    if scene.goal is not None:
        lo.append(np.asarray(scene.goal))
        hi.append(np.asarray(scene.goal))
    if scene.terrain is not None:
        t = scene.terrain
        heights = np.asarray(t.heights, dtype=float)
        nrow, ncol = heights.shape
        lo.append(np.array([t.origin[0], t.origin[1], heights.min()]))
        hi.append(np.array([t.origin[0] + (ncol - 1) * t.resolution,
                            t.origin[1] + (nrow - 1) * t.resolution, heights.max()]))  # fmt: skip
    floor_lo = np.array([f.xmin - 0.5, f.ymin - 0.5, -np.inf])
    floor_hi = np.array([f.xmax + 0.5, f.ymax + 0.5, np.inf])
    low = np.clip(np.min(lo, axis=0), floor_lo, floor_hi)
    high = np.clip(np.max(hi, axis=0), floor_lo, floor_hi)
    low[2] = min(low[2], 0.0)
    return low, high


def camera_axes(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Rows: the camera's forward, right and up directions in the world."""
    a, e = math.radians(azimuth_deg), math.radians(elevation_deg)
    forward = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    right = np.array([math.sin(a), -math.cos(a), 0.0])
    return np.stack([forward, right, np.cross(right, forward)])


def fit_distance(
    points: np.ndarray, lookat: np.ndarray, view: tuple[float, float], fovy_deg: float,
    aspect: float,
) -> float:  # fmt: skip
    """The smallest distance from `lookat` at which a camera looking along `view` (azimuth,
    elevation) sees every point: for each, depth + d must reach |x| / tan(fovx/2) and
    |y| / tan(fovy/2)."""
    forward, right, up = camera_axes(*view)
    rel = np.asarray(points, dtype=float) - lookat
    ty = math.tan(math.radians(fovy_deg) / 2)
    tx = ty * aspect
    need = np.maximum(np.abs(rel @ right) / tx, np.abs(rel @ up) / ty) - rel @ forward
    return float(need.max())


def viewpoint(
    name: str,
    scene: Scene,
    base: tuple[float, float, float] | None = None,
    focus: tuple[float, float, float] | None = None,
    fovy_deg: float = 45.0,
    aspect: float = 4 / 3,
) -> Viewpoint:
    """The viewpoint `name` for `scene`, with the robot's base at `base` (x, y, yaw; default the
    scene's start pose); `focus` is the point a close-up centres on (default above the base)."""
    if name not in VIEWS:
        raise ValueError(f"unknown view {name!r} (known: {', '.join(VIEWS)})")
    b = scene.base_start
    x, y, yaw = base if base is not None else (b.x, b.y, b.yaw)
    yaw_deg = math.degrees(yaw)
    if name == "robot":
        look = focus if focus is not None else (x, y, ROBOT_HEIGHT_M * 0.7)
        return closeup(look, yaw_deg + 40.0)
    lo, hi = content_box(scene)
    corners = np.array([[(lo, hi)[i][0], (lo, hi)[j][1], (lo, hi)[k][2]]
                        for i in (0, 1) for j in (0, 1) for k in (0, 1)])  # fmt: skip
    points = np.vstack([corners, [[x, y, 0.0], [x, y, ROBOT_HEIGHT_M]]])
    lookat = (lo + hi) / 2
    relative, elevation = _ANGLES[name]
    azimuth = 90.0 if relative is None else yaw_deg + relative
    d = MARGIN * fit_distance(points, lookat, (azimuth, elevation), fovy_deg, aspect)
    return Viewpoint(name, tuple(float(v) for v in lookat), d, azimuth, elevation)
