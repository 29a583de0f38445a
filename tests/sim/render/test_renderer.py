"""Offscreen pictures of orchard seed 0 at 320 x 240: lit and far brighter than the model
without the visual additions (which renders nearly black), fruit and robot plainly visible,
the copy posed exactly as the physics model."""

import mujoco
import numpy as np
import pytest

from picksim.scenes import generators
from picksim.sim.render import renderer as renderer_module
from picksim.sim.render.renderer import WorldRenderer
from picksim.sim.render.views import DEFAULT_VIEWS, viewpoint
from picksim.sim.world import build_world
from tests.sim.render.render_helpers import fruit_pixels, require_gl

W, H = 320, 240
MIN_MEAN = 100
"""Mean brightness (0..255) a lit picture must reach."""
MIN_GAIN = 60
"""...and how much brighter than the model without the visual additions it must be. That one
measured 7-15 (overview, side) and 20-32 (robot close-up) on the five generators at seed 0,
and 33-75 from the top, where the headlight meets the floor head on; the lit model 140-205."""
MIN_RATIO = 4
"""In the oblique views, the lit mean is at least this many times the unlit one."""


@pytest.fixture(scope="module")
def world(robot):
    return build_world(generators.generate("orchard", 0), robot)


@pytest.fixture(scope="module")
def renderer(world):
    require_gl()
    with WorldRenderer(world, W, H) as r:
        yield r


def _view(r, world, name, **kw):
    return viewpoint(name, world.scene, fovy_deg=r.fovy_deg, aspect=r.aspect, **kw)


def _robot_geoms(world):
    return [
        g for g in range(world.model.ngeom) if world.model.geom_bodyid[g] in world.robot_body_ids
    ]


def _ripe_fruit_geoms(world):
    return [world.model.geom(f"fruit/{f.name}").id for f in world.scene.fruit if f.ripe]


def test_lit_pictures_are_far_brighter_than_the_unlit_model(renderer, world, monkeypatch):
    lit = {v: renderer.render(_view(renderer, world, v)).mean() for v in (*DEFAULT_VIEWS, "robot")}
    # the same code on the physics model itself (no lights, no sky): what a render gave before
    monkeypatch.setattr(renderer_module, "render_model", lambda w, width, height: w.model)
    with WorldRenderer(world, W, H) as old:
        unlit = {v: old.render(_view(old, world, v)).mean() for v in lit}
    for v in lit:
        assert lit[v] > MIN_MEAN and lit[v] > unlit[v] + MIN_GAIN, (v, lit[v], unlit[v])
        if v != "top":
            assert unlit[v] < 40, (v, unlit[v])  # nearly black: the reason for this module
            assert lit[v] > MIN_RATIO * unlit[v], (v, lit[v], unlit[v])


def test_fruit_pixels_have_the_fruit_colour_and_are_fruit(renderer, world):
    fruit = _ripe_fruit_geoms(world)
    for name, at_least in (("robot", 50), ("overview", 8), ("side", 8), ("top", 8)):
        view = _view(renderer, world, name)
        coloured = fruit_pixels(renderer.render(view))
        is_fruit = np.isin(renderer.segment(view), fruit)
        assert coloured.sum() >= at_least, (name, coloured.sum())
        # honest: (almost) every fruit-coloured pixel shows a fruit, most fruit pixels count
        assert (coloured & is_fruit).sum() >= 0.95 * coloured.sum(), name
        assert coloured.sum() >= 0.3 * is_fruit.sum(), (name, coloured.sum(), is_fruit.sum())


def test_robot_is_visible_in_every_view(renderer, world):
    robot = _robot_geoms(world)
    for name, at_least in (("overview", 200), ("side", 200), ("top", 200), ("robot", 2000)):
        seg = renderer.segment(_view(renderer, world, name))
        assert np.isin(seg, robot).sum() >= at_least, name
        assert (seg == -1).sum() < seg.size  # and not only sky


def test_pose_puts_the_copy_in_the_physics_state(renderer, world):
    data = world.new_data()
    data.qpos[world.qpos_adr[0]] += 1.0  # the base 1 m along x
    data.qpos[world.qpos_adr[4]] -= 0.5  # the shoulder lifted
    mujoco.mj_forward(world.model, data)
    before = renderer.segment(_view(renderer, world, "top"))
    renderer.pose(data.qpos)
    try:
        assert np.array_equal(renderer.data.xpos, data.xpos)
        assert np.array_equal(renderer.data.site_xpos, data.site_xpos)
        after = renderer.segment(_view(renderer, world, "top"))
        robot = _robot_geoms(world)
        assert (np.isin(before, robot) != np.isin(after, robot)).sum() > 50
    finally:
        renderer.pose(world.new_data().qpos)


def test_picture_size_is_checked(world):
    with pytest.raises(ValueError, match="16..4096"):
        WorldRenderer(world, 8, 240)
