"""A swaying fruit that the cup reaches the end of its approach line without is closed in on
again (a new checked line to where it is then), a bounded number of times, and a fruit missed
every time fails at the approach with the reason, without a contact.

The miss is forced (`contact_miss` patched) on a sway too small to move the fruit, so that what
is tested is the episode's handling of a miss, not a sway phase that happens to give one."""

import numpy as np

import picksim.sim.episode.near_fruit as near_fruit
from picksim.scenes.generators import generate
from picksim.sim.episode.near_fruit import APPROACH_CHASES
from picksim.sim.episode.pick_episode import PickEpisode
from picksim.sim.world import build_world

SCENE = generate("orchard", 0, rows=1, trees_per_row=2)
MISSED_M = 0.03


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


def test_a_target_that_never_settles_is_re_aimed_for_a_bounded_time(robot, monkeypatch):
    """A fruit that moves faster than the cup closes in had its approach line re-aimed at every
    control period, each new line followed over the time left, and the cup never arrived
    (trellis 22702 at sway 0.08, tomato_1_6: 100 s and 1700 re-aims, and counting). Here the
    contact point jumps 3 cm sideways at every look until GUARD_S of simulated time (so that
    the code before this ends too): the re-aiming stops after REAIM_WINDOW_S, says so, and the
    pick ends long before GUARD_S."""
    guard_s = 40.0
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None, sway_m=1e-6)
    events: list[str] = []
    episode._event = lambda text, level="INFO": events.append(text)
    real, looks = near_fruit.contact_point, [0]

    def jumping(*args):
        looks[0] += 1
        point = real(*args)
        if episode.data.time > guard_s:
            return point
        return point + np.array([0.0, 0.015 if looks[0] % 2 else -0.015, 0.0])

    monkeypatch.setattr(near_fruit, "contact_point", jumping)
    fruit = episode.next_fruit([f for f in SCENE.fruit if f.ripe])
    episode._remaining = [f for f in SCENE.fruit if f.ripe]
    out = episode.pick(fruit)
    kept = [e for e in events if f"{near_fruit.REAIM_WINDOW_S:.0f} s of re-aiming" in e]
    assert kept and sum("re-aim" in e for e in events) > 50, events[:5]
    assert episode.data.time < guard_s / 2, (episode.data.time, out.reason)
    assert out.contacts == 0 and not out.touched
