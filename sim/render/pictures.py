"""Pictures of a scene, composed: the views asked for in one grid image (see `png.grid`)."""

from __future__ import annotations

import numpy as np

from picksim.sim.render.png import grid
from picksim.sim.render.renderer import WorldRenderer
from picksim.sim.render.views import DEFAULT_VIEWS, viewpoint
from picksim.sim.world import World


def scene_picture(
    world: World,
    width: int,
    height: int,
    views: tuple[str, ...] = DEFAULT_VIEWS,
    qpos: np.ndarray | None = None,
    labels: bool = True,
) -> np.ndarray:
    """The world (at its start pose, or in joint state `qpos`) from each view, width x height
    pixels each, in one grid; RenderUnavailable when there is no GL."""
    with WorldRenderer(world, width, height) as r:
        if qpos is not None:
            r.pose(qpos)
        base = tuple(float(v) for v in r.data.qpos[world.qpos_adr[:3]])
        images = [
            r.render(
                viewpoint(v, world.scene, base=base, fovy_deg=r.fovy_deg, aspect=r.aspect),
                v if labels else "",
            )
            for v in views
        ]
    return grid(images)
