"""Filling the bin: fruit released where `drop_spots` says land in it, judged by MuJoCo.

Regression (orchard seed 1022, the 16th fruit of the episode): released over the bin's centre,
apple_0_2_1 bounced off the pile, over the front wall, and wedged against the arm's pedestal
(808 steps of robot contact to the end of the episode). Over the centre, fruit also stack into a
tower above the rim (the rolling friction that lets a dropped fruit come to rest balances one
on another).
"""

import mujoco
import numpy as np
import pytest

from picksim.planner.pick.drop import DROP_HEIGHTS_M, BinFruit, drop_spots
from picksim.planner.pick.reach_oracle import ripe_fruit
from picksim.robots import parts
from picksim.scenes.generators import generate
from picksim.sim.world import build_world

FALL_S, SETTLE_S = 0.6, 1.5


def _fill(robot, seed: int, spot_rule, height: float = DROP_HEIGHTS_M[0]) -> tuple[int, int]:
    """Release every ripe fruit of orchard `seed` one by one over the bin (the arm at home, the
    fruit's bottom `height` over the rim, as the drop stage lets go of it) at the spot
    `spot_rule(fruit, contents)` gives; (landed, dropped)."""
    scene = generate("orchard", seed)
    world = build_world(scene, robot)
    model, data = world.model, world.new_data()
    center, half = parts.bin_inner_box()
    base = model.body("mobile_base").id
    rot, origin = data.xmat[base].reshape(3, 3).copy(), data.xpos[base].copy()
    fruit = ripe_fruit(scene)[:16]
    contents: list[BinFruit] = []
    names: list[str] = []
    for f in fruit:
        data.eq_active[model.equality(f"stem/{f.name}").id] = 0
        joint = model.joint(f"fruit/{f.name}")
        adr, dof = joint.qposadr[0], joint.dofadr[0]
        xy = spot_rule(f, contents)
        hold = f.radius + 0.002
        local = np.array([xy[0], xy[1], center[2] + half[2] + height + hold])
        data.qpos[adr : adr + 3] = origin + rot @ local
        data.qpos[adr + 3 : adr + 7] = (1.0, 0.0, 0.0, 0.0)
        data.qvel[dof : dof + 6] = 0.0
        for _ in range(int(FALL_S / model.opt.timestep)):
            mujoco.mj_step(model, data)
        body = model.body(f"fruit/{f.name}").id
        at = rot.T @ (data.xpos[body] - origin)
        if np.all(np.abs(at - np.array(center)) <= np.array(half) + 1e-3):
            contents.append(BinFruit(tuple(at.tolist()), f.radius))
            names.append(f.name)
        for _ in range(int(SETTLE_S / model.opt.timestep)):  # until the next fruit comes
            mujoco.mj_step(model, data)
    landed = 0
    for name in names:  # in the bin when let go, and still there
        at = rot.T @ (data.xpos[model.body(f"fruit/{name}").id] - origin)
        landed += bool(np.all(np.abs(at - np.array(center)) <= np.array(half) + 1e-3))
    return landed, len(fruit)


def test_an_empty_bin_is_filled_from_its_centre():
    center, _ = parts.bin_inner_box()
    spots = drop_spots(0.04)
    assert np.allclose(spots[0], center[:2])
    assert len(spots) == 9


def test_a_spot_with_a_fruit_under_it_comes_after_the_free_ones():
    center, _ = parts.bin_inner_box()
    lying = BinFruit((center[0], center[1], center[2] - 0.04), 0.04)
    spots = drop_spots(0.04, [lying])
    assert np.allclose(spots[-1], center[:2])
    assert not np.allclose(spots[0], center[:2])


@pytest.mark.parametrize("seed", [1005, 1013])
def test_fruit_dropped_at_the_lowest_spot_all_land_in_the_bin(robot, seed):
    landed, dropped = _fill(robot, seed, lambda f, contents: drop_spots(f.radius, contents)[0])
    assert landed == dropped == 16


def test_fruit_dropped_from_the_second_height_all_land_clear_of_the_walls(robot):
    """Seed 7113 from 0.3 m: with the spots one radius from the walls, a corner drop bounced
    over the rim (15 of 16 landed); WALL_GAP_M keeps them clear."""
    rule = lambda f, contents: drop_spots(f.radius, contents)[0]  # noqa: E731
    assert _fill(robot, 7113, rule, DROP_HEIGHTS_M[1]) == (16, 16)


def test_fruit_dropped_over_the_centre_do_not_all_land(robot):
    """The reference the spots are measured against: the old rule loses fruit on seed 1013."""
    center, _ = parts.bin_inner_box()
    landed, dropped = _fill(robot, 1013, lambda f, contents: np.array(center[:2]))
    assert landed < dropped
