"""Scenes as MuJoCo bodies: every generator compiles alone, steps 1 s cleanly, fruit stay put."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from conftest import CASES

from picksim.scenes import GENERATORS
from picksim.scenes.model import Scene
from picksim.scenes.mujoco_bodies import KIND_RGBA, add_scene_to_spec


def compile_scene(scene: Scene) -> tuple[mujoco.MjModel, mujoco.MjData]:
    spec = mujoco.MjSpec()
    add_scene_to_spec(spec, scene)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    return model, data


def fruit_positions(model: mujoco.MjModel, data: mujoco.MjData, scene: Scene) -> np.ndarray:
    return np.array([data.body(f"fruit/{f.name}").xpos for f in scene.fruit]).reshape(-1, 3)


@pytest.mark.parametrize("name, seed", CASES)
def test_scene_steps_one_second_without_warnings_and_fruit_stay_put(scene_of, name, seed):
    scene = scene_of(name, seed)
    model, data = compile_scene(scene)
    start = fruit_positions(model, data, scene)
    np.testing.assert_allclose(start, np.reshape([f.pos for f in scene.fruit], (-1, 3)), atol=1e-12)
    for _ in range(int(round(1.0 / model.opt.timestep))):
        mujoco.mj_step(model, data)
    assert not data.warning.number.any(), data.warning.number
    assert data.ncon == 0  # generated fruit touch nothing
    if scene.fruit:
        drift = np.linalg.norm(fruit_positions(model, data, scene) - start, axis=1)
        assert drift.max() < 1e-3


@pytest.mark.parametrize("name", GENERATORS)
def test_names_geoms_and_colours_follow_the_scene(scene_of, name):
    scene = scene_of(name, 0)
    model, _ = compile_scene(scene)
    for p in scene.primitives:
        geom = model.geom(p.name)
        assert geom.bodyid[0] == 0  # static, in the worldbody
        assert geom.contype[0] == 1 and geom.conaffinity[0] == 1
        np.testing.assert_allclose(geom.rgba, KIND_RGBA[p.kind])
        np.testing.assert_allclose(geom.size[: len(p.size)], p.size)
    for f in scene.fruit:
        body = model.body(f"fruit/{f.name}")
        assert model.body_mass[body.id] == pytest.approx(f.mass_kg)
        assert model.geom(f"fruit/{f.name}").size[0] == f.radius
        assert model.jnt_type[model.joint(f"fruit/{f.name}").id] == mujoco.mjtJoint.mjJNT_FREE
    for b in scene.bins:
        assert sum(model.geom(i).name.startswith(f"bin/{b.name}/") for i in range(model.ngeom)) == 5
    floor = "scene/terrain" if scene.terrain else "scene/floor"
    assert model.geom(floor).bodyid[0] == 0


def test_stems_are_active_welds_to_the_world_anchored_at_the_stem(scene_of):
    scene = scene_of("orchard", 0)
    model, data = compile_scene(scene)
    assert model.neq == len(scene.fruit)
    for f in scene.fruit:
        eq = model.equality(f"stem/{f.name}")
        assert eq.type[0] == mujoco.mjtEq.mjEQ_WELD and bool(eq.active0[0])
        assert eq.obj1id[0] == model.body(f"fruit/{f.name}").id and eq.obj2id[0] == 0
        np.testing.assert_allclose(eq.data[:3], f.stem_anchor)
        np.testing.assert_allclose(eq.data[3:6], np.subtract(f.stem_anchor, f.pos))
    assert np.abs(data.efc_pos[: data.nefc]).max() < 1e-12  # satisfied at the start


def test_a_released_stem_lets_the_fruit_fall(scene_of):
    """The weld is what holds the fruit: switching it off (as sim does to detach) drops it."""
    scene = scene_of("orchard", 0)
    model, data = compile_scene(scene)
    released = scene.fruit[0]
    data.eq_active[model.equality(f"stem/{released.name}").id] = 0
    for _ in range(int(round(0.2 / model.opt.timestep))):
        mujoco.mj_step(model, data)
    heights = fruit_positions(model, data, scene)[:, 2]
    assert heights[0] < released.pos[2] - 0.05
    np.testing.assert_allclose(heights[1:], [f.pos[2] for f in scene.fruit[1:]], atol=1e-3)


def test_terrain_heights_match_the_scene(scene_of):
    scene = scene_of("mountain", 1)
    model, data = compile_scene(scene)
    t = scene.terrain
    heights = np.asarray(t.heights)
    rng = np.random.default_rng(0)
    geom_id = np.zeros(1, dtype=np.int32)
    for i, j in rng.integers(0, heights.shape, size=(40, 2)):
        top = np.array([t.origin[0] + j * t.resolution, t.origin[1] + i * t.resolution, 100.0])
        distance = mujoco.mj_ray(model, data, top, np.array([0.0, 0.0, -1.0]), None, 1, -1, geom_id)
        assert 100.0 - distance == pytest.approx(heights[i, j], abs=1e-5)
