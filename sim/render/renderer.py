"""Offscreen pictures of a world in a given joint state, from named viewpoints.

    with WorldRenderer(world, 320, 240) as r:
        r.pose(world.new_data().qpos)
        image = r.render(viewpoint("overview", world.scene))   # (240, 320, 3) uint8

The picture is drawn from the render-only copy of the model (`look.render_model`), posed by
copying the physics model's qpos into it and running kinematics; nothing is stepped.
"""

from __future__ import annotations

import mujoco
import numpy as np

from picksim.sim.render.gl import make_context
from picksim.sim.render.look import render_model
from picksim.sim.render.views import Viewpoint
from picksim.sim.world import World

MIN_SIZE, MAX_SIZE = 16, 4096
"""Allowed width and height of one view, pixels."""


def _font_scale(height: int) -> mujoco.mjtFontScale:
    """The label font: MuJoCo's 100% size in small pictures, 150% from 400 pixels high."""
    return (
        mujoco.mjtFontScale.mjFONTSCALE_100 if height < 400 else mujoco.mjtFontScale.mjFONTSCALE_150
    )


class WorldRenderer:
    """One GL context and one render model for `world`, pictures of width x height pixels."""

    def __init__(self, world: World, width: int, height: int) -> None:
        if not (MIN_SIZE <= width <= MAX_SIZE and MIN_SIZE <= height <= MAX_SIZE):
            raise ValueError(f"picture size must be {MIN_SIZE}..{MAX_SIZE} pixels a side")
        self.world = world
        self.width, self.height = int(width), int(height)
        self.model = render_model(world, width, height)
        self.data = mujoco.MjData(self.model)
        self._context = make_context(width, height)
        try:
            self._mjr = mujoco.MjrContext(self.model, _font_scale(self.height))
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
        except Exception:
            self._context.free()
            raise
        self._scene = mujoco.MjvScene(self.model, maxgeom=max(1000, 2 * self.model.ngeom))
        self._option = mujoco.MjvOption()
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False  # slow on software GL
        self._rect = mujoco.MjrRect(0, 0, self.width, self.height)
        self.pose(world.new_data().qpos)

    @property
    def aspect(self) -> float:
        return self.width / self.height

    @property
    def fovy_deg(self) -> float:
        return float(self.model.vis.global_.fovy)

    def pose(self, qpos: np.ndarray) -> None:
        """Put the render model in the physics model's joint state `qpos` (full vector)."""
        self.data.qpos[:] = np.asarray(qpos, dtype=float)
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_camlight(self.model, self.data)

    def _draw(self, view: Viewpoint, label: str, segment: bool) -> None:
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = view.lookat
        camera.distance = view.distance
        camera.azimuth = view.azimuth_deg
        camera.elevation = view.elevation_deg
        self._context.make_current()
        flags = self._scene.flags
        flags[mujoco.mjtRndFlag.mjRND_SEGMENT] = segment
        flags[mujoco.mjtRndFlag.mjRND_IDCOLOR] = segment
        mujoco.mjv_updateScene(self.model, self.data, self._option, None, camera,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)  # fmt: skip
        mujoco.mjr_render(self._rect, self._scene, self._mjr)
        if label and not segment:
            mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT,
                               self._rect, label, "", self._mjr)  # fmt: skip

    def _read(self) -> np.ndarray:
        rgb = np.empty((self.height, self.width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(rgb, None, self._rect, self._mjr)
        return np.flipud(rgb)  # GL's first row is the bottom one

    def render(self, view: Viewpoint, label: str = "") -> np.ndarray:
        """An RGB picture (height, width, 3) uint8 of the current pose; `label` is written in
        its top-left corner."""
        self._draw(view, label, segment=False)
        return self._read()

    def segment(self, view: Viewpoint) -> np.ndarray:
        """Which geom each pixel shows (height, width) int, -1 for the sky: for tests and
        measurements of what a picture holds."""
        self._draw(view, "", segment=True)
        rgb = self._read().astype(np.int64)
        segid = rgb[..., 0] + (rgb[..., 1] << 8) + (rgb[..., 2] << 16)  # 0: background
        geom_of = np.full(self._scene.ngeom + 1, -1, dtype=np.int64)
        for g in self._scene.geoms[: self._scene.ngeom]:
            if g.segid >= 0 and g.objtype == mujoco.mjtObj.mjOBJ_GEOM:
                geom_of[g.segid + 1] = g.objid
        return geom_of[np.clip(segid, 0, len(geom_of) - 1)]

    def close(self) -> None:
        """Free the GL resources (the context is made current first: they belong to it)."""
        if self._context is not None:
            self._context.make_current()
            self._mjr.free()
            self._context.free()
            self._context = None

    def __enter__(self) -> WorldRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
