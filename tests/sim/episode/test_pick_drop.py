"""Carrying the fruit to the bin: the fruit in the cup is part of the planning model.

Regression (orchard seed 30, apple_1_2_1, issue 5): the drop path was planned for the arm's
spheres only; the held fruit, 16 cm beyond the tool, swept through branch_1_2_0, the weld dragged
the wrist 0.5 rad off its trajectory and the tool hit the branch (32-40 steps in contact).
"""

import mujoco
import numpy as np
import pytest

from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate
from picksim.sim.episode.equality import activate_weld_here
from picksim.sim.episode.pick_episode import FruitOutcome, PickEpisode
from picksim.sim.world import build_world

SEED, FRUIT = 30, "apple_1_2_1"
Q_AFTER_PULL = np.array(
    [4.042163, 2.135216, 2.001913, -0.189501, -0.723475, 1.557787, -3.976742, -1.381573, 0.0]
)
"""The robot where the stem of apple_1_2_1 gave way in the seed-30 episode."""
HOLD_OFFSET = np.array([0.0, 0.0, 0.1608])
"""The fruit centre in the tool frame, as the suction weld held it."""


@pytest.fixture(scope="module")
def holding():
    """Seed 30's world with the robot holding apple_1_2_1 just off its stem."""
    world = build_world(generate("orchard", SEED), load_robot())
    episode = PickEpisode(world, "de-astar", SEED, None)
    model, data = world.model, episode.data
    data.qpos[world.qpos_adr] = Q_AFTER_PULL
    episode.exec.command(Q_AFTER_PULL.copy(), np.zeros(len(Q_AFTER_PULL)))
    mujoco.mj_forward(model, data)
    tool, body = model.body("tool").id, model.body(f"fruit/{FRUIT}").id
    adr = model.jnt_qposadr[model.body_jntadr[body]]
    data.qpos[adr : adr + 3] = data.xpos[tool] + data.xmat[tool].reshape(3, 3) @ HOLD_OFFSET
    data.eq_active[model.equality(f"stem/{FRUIT}").id] = 0
    mujoco.mj_forward(model, data)
    activate_weld_here(model, data, model.equality(f"suction/{FRUIT}").id)
    episode.held = FRUIT
    episode.contacts.allow({model.geom(f"fruit/{FRUIT}").id})
    return episode, next(f for f in world.scene.fruit if f.name == FRUIT)


def test_payload_is_the_fruit_as_the_cup_holds_it(holding):
    episode, fruit = holding
    payload = episode._payload(fruit)
    assert payload.radius == fruit.radius
    assert np.allclose(payload.center, HOLD_OFFSET, atol=1e-9)


def test_drop_keeps_the_held_fruit_and_the_robot_off_the_tree(holding):
    episode, fruit = holding
    world, data = episode.world, episode.data
    model = world.model
    body = model.body(f"fruit/{fruit.name}").id
    payload = episode._payload(fruit)
    drop = episode.planner.drop_configuration(
        episode.exec.q(), episode.others(), fruit, episode.rng, payload
    )
    assert drop is not None
    fruit_touched: set[str] = set()
    step = episode.exec.step

    def watched_step():
        step()
        for c in data.contact[: data.ncon]:
            b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            if body in (b1, b2) and c.dist < 0:
                other = c.geom2 if b1 == body else c.geom1
                if model.geom_bodyid[other] not in world.robot_body_ids:
                    fruit_touched.add(model.geom(other).name)

    episode.exec.step = watched_step
    reason = episode.motion.move_arm(drop, FruitOutcome(fruit.name), None, "drop", payload)
    assert reason == ""
    assert fruit_touched == set()
    assert episode.contacts.attempt.steps_in_contact == 0, episode.contacts.attempt.touched
    # the fruit came along: still in the cup, over the bin
    tool = model.body("tool").id
    held_at = data.xmat[tool].reshape(3, 3).T @ (data.xpos[body] - data.xpos[tool])
    assert np.allclose(held_at, HOLD_OFFSET, atol=5e-3)
