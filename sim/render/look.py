"""The render-only copy of a world's model: the same scene and robot, plus lights, a sky, a
checkered floor and a brighter headlight. Only `visual` settings, lights, textures and
materials are added, none of which enter the dynamics, and the simulation never sees this copy:
it is compiled apart and posed from the physics model's joint positions.
"""

from __future__ import annotations

import mujoco

from picksim.sim.world import World, build_spec

SKY_TOP = (0.42, 0.62, 0.88)
SKY_HORIZON = (0.90, 0.94, 1.0)
FLOOR_CHECKER = ((0.62, 0.66, 0.56), (0.50, 0.54, 0.45))
FLOOR_TILE_M = 1.0
"""Edge of one floor checker square, metres."""
HEADLIGHT = {"ambient": 0.35, "diffuse": 0.45, "specular": 0.05}
SUN_DIR = (-0.35, -0.25, -1.0)
"""Direction the sunlight travels (down, slightly from +x +y)."""


def add_lights(spec: mujoco.MjSpec) -> None:
    """A sun (directional, no shadows: they cost much on software GL), a weaker fill light from
    the other side, and a brighter headlight so that faces away from both are not black."""
    hl = spec.visual.headlight
    hl.ambient = [HEADLIGHT["ambient"]] * 3
    hl.diffuse = [HEADLIGHT["diffuse"]] * 3
    hl.specular = [HEADLIGHT["specular"]] * 3
    for name, direction, diffuse in (
        ("render/sun", SUN_DIR, 0.55),
        ("render/fill", (-SUN_DIR[0], -SUN_DIR[1], SUN_DIR[2]), 0.25),
    ):
        spec.worldbody.add_light(
            name=name,
            type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
            pos=[0.0, 0.0, 10.0],
            dir=list(direction),
            diffuse=[diffuse] * 3,
            specular=[0.1] * 3,
            ambient=[0.0] * 3,
            castshadow=False,
        )


def add_sky(spec: mujoco.MjSpec) -> None:
    """A gradient skybox: blue above, pale at the horizon (the background of every view)."""
    spec.add_texture(
        name="render/sky",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=list(SKY_TOP),
        rgb2=list(SKY_HORIZON),
        width=256,
        height=1536,
    )


def add_floor_material(spec: mujoco.MjSpec) -> None:
    """A checker on the flat floor, so that distances and the ground plane read at a glance."""
    geoms = [g for g in spec.geoms if g.name == "scene/floor"]
    if not geoms:
        return  # a terrain (heightfield) keeps its plain colour
    spec.add_texture(
        name="render/floor",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=list(FLOOR_CHECKER[0]),
        rgb2=list(FLOOR_CHECKER[1]),
        width=64,
        height=64,
    )
    material = spec.add_material(name="render/floor", texuniform=True, specular=0.1)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "render/floor"
    material.texrepeat = [1.0 / FLOOR_TILE_M, 1.0 / FLOOR_TILE_M]
    for g in geoms:
        g.material = "render/floor"
        g.rgba = [1.0, 1.0, 1.0, 1.0]  # the texture's own colours, not tinted


def render_model(world: World, width: int, height: int) -> mujoco.MjModel:
    """The world's scene and robot compiled again with the visual additions, for buffers of
    width x height. Its joints (qpos layout), bodies, geoms and sites are those of `world.model`,
    index for index."""
    spec = build_spec(world.scene, world.robot)
    spec.visual.global_.offwidth = int(width)
    spec.visual.global_.offheight = int(height)
    add_lights(spec)
    add_sky(spec)
    add_floor_material(spec)
    model = spec.compile()
    same = (model.nq, model.njnt, model.nbody, model.ngeom, model.nsite)
    if same != (world.model.nq, world.model.njnt, world.model.nbody, world.model.ngeom,
                world.model.nsite):  # fmt: skip
        raise RuntimeError("the render model's joints or geoms differ from the physics model's")
    return model
