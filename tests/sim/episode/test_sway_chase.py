"""A swaying fruit that the cup reaches the end of its approach line without is closed in on
again (a new checked line to where it is then), a bounded number of times, and a fruit missed
every time fails at the approach with the reason, without a contact.

The miss is forced (`contact_miss` patched) on a sway too small to move the fruit, so that what
is tested is the episode's handling of a miss, not a sway phase that happens to give one."""

import pytest

import picksim.sim.episode.near_fruit as near_fruit
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate
from picksim.sim.episode.near_fruit import APPROACH_CHASES
from picksim.sim.episode.pick_episode import PickEpisode
from picksim.sim.world import build_world

SCENE = generate("orchard", 0, rows=1, trees_per_row=2)
MISSED_M = 0.03


@pytest.fixture(scope="module")
def robot():
    return load_robot()


def _pick(robot, monkeypatch, misses: int):
    """The first fruit's pick, the first `misses` misses measured reported as MISSED_M."""
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None, sway_m=1e-6)
    assert episode.sway.active
    events: list[str] = []
    episode._event = lambda text, level="INFO": events.append(text)
    real, asked = near_fruit.contact_miss, []

    def miss(*args):
        asked.append(1)
        return MISSED_M if len(asked) <= misses else real(*args)

    monkeypatch.setattr(near_fruit, "contact_miss", miss)
    fruit = episode.next_fruit([f for f in SCENE.fruit if f.ripe])
    episode._remaining = [f for f in SCENE.fruit if f.ripe]
    return episode.pick(fruit), events


def test_a_missed_swaying_fruit_is_closed_in_on_again_and_picked(robot, monkeypatch):
    out, events = _pick(robot, monkeypatch, misses=1)
    assert out.picked, out.reason
    assert sum("closing in again" in e for e in events) == 1
    assert out.contacts == 0 and not out.touched


def test_a_swaying_fruit_missed_every_time_fails_at_the_approach(robot, monkeypatch):
    out, events = _pick(robot, monkeypatch, misses=10**6)
    assert not out.picked and out.stage == "approach"
    assert f"closed in again {APPROACH_CHASES} times" in out.reason
    assert sum("closing in again" in e for e in events) == APPROACH_CHASES
    assert out.contacts == 0 and not out.touched
