"""The planner sees a swaying fruit as the line its sway sweeps, not where it is at one instant:
a fruit seen at one end of its swing is twice the amplitude away half a period later.

Independent references: the fruit's own MuJoCo positions over a whole sway period must lie in
the envelope `others()` reports at any instant, and the capsule obstacle must hold every point
of the swept spheres (its signed distance against the spheres' own)."""

import numpy as np
import pytest

from picksim.planner.pick.pick_planner import OBSTACLE_MARGIN_M, SwayingFruit, fruit_obstacle
from picksim.scenes.generators import generate
from picksim.scenes.geometry import signed_distance
from picksim.scenes.model import Fruit
from picksim.sim.episode.pick_episode import PickEpisode
from picksim.sim.world import build_world

SCENE = generate("orchard", 0, rows=1, trees_per_row=2)
AMPLITUDE_M = 0.04


def test_the_capsule_of_a_swaying_fruit_holds_every_sphere_on_its_line():
    fruit = SwayingFruit("f", (1.0, 2.0, 1.5), 0.035, (1.0, 2.0, 1.6), 5.0,
                         sway=(0.03, -0.02, 0.0))  # fmt: skip
    capsule = fruit_obstacle(fruit)
    assert capsule.shape == "capsule" and capsule.kind == "fruit"
    rng = np.random.default_rng(0)
    for s in np.linspace(-1.0, 1.0, 9):
        centre = np.add(fruit.pos, s * np.asarray(fruit.sway))
        on_sphere = centre + fruit.radius * _unit(rng.normal(size=(50, 3)))
        assert (signed_distance(on_sphere, capsule) <= 1e-9).all()
    beyond = np.add(fruit.pos, 1.0 * np.asarray(fruit.sway)) + np.array([0.0, 0.0, 0.04])
    assert signed_distance(beyond[None], capsule)[0] > 0.0
    still = fruit_obstacle(Fruit("g", (0.0, 0.0, 1.0), 0.03, (0.0, 0.0, 1.1), 5.0))
    assert still.shape == "sphere" and still.size == (0.03,)


def test_others_reports_envelopes_that_hold_the_fruit_over_a_whole_period(robot):
    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None, sway_m=AMPLITUDE_M)
    model, data = episode.world.model, episode.data
    names = [f.name for f in SCENE.fruit]
    bodies = [model.body(f"fruit/{n}").id for n in names]
    seen = episode.others()
    assert all(isinstance(f, SwayingFruit) for f in seen)
    assert all(np.linalg.norm(f.sway) == pytest.approx(AMPLITUDE_M) for f in seen)
    periods = 2 * np.pi / episode.sway.omega
    worst = 0.0
    while data.time < periods.max():
        episode.exec.step()
        for f, body in zip(seen, bodies):
            d = _to_segment(data.xpos[body], f.pos, f.sway)
            worst = max(worst, d)
    # within half the planner's margin (measured: 5.9 mm, one fruit leaning on the tree, off
    # its line; along the line none passes its ends by 0.1 mm)
    assert worst < OBSTACLE_MARGIN_M / 2, f"a fruit left its envelope by {worst * 1e3:.1f} mm"
    later = episode.others()  # the envelope does not move with the fruit along it
    for a, b in zip(seen, later):
        assert np.linalg.norm(np.subtract(a.pos, b.pos)) < 0.005


def test_a_fruit_off_its_stem_or_with_no_sway_is_a_sphere_where_it_is(robot):
    still = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None)
    assert not any(isinstance(f, SwayingFruit) for f in still.others())
    swaying = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None, sway_m=AMPLITUDE_M)
    first = SCENE.fruit[0].name
    swaying.data.eq_active[swaying.world.model.equality(f"stem/{first}").id] = 0
    seen = {f.name: f for f in swaying.others()}
    assert not isinstance(seen[first], SwayingFruit)
    assert all(isinstance(f, SwayingFruit) for n, f in seen.items() if n != first)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _to_segment(p, mid, half) -> float:
    """Distance from p to the segment mid - half .. mid + half."""
    p, mid, half = (np.asarray(x, dtype=float) for x in (p, mid, half))
    s = np.clip(np.dot(p - mid, half) / np.dot(half, half), -1.0, 1.0)
    return float(np.linalg.norm(p - (mid + s * half)))


def test_a_swaying_fruit_is_planned_for_at_the_middle_of_its_sway(robot, monkeypatch):
    """A swaying fruit starts anywhere on the line its sway sweeps, and can swing twice the
    amplitude from where it started: its stance is planned for the middle of that line, so
    that the cup's pre-grasp keeps STANDOFF_M less at most the amplitude from it (orchard 22702
    at sway 0.08: apple_1_3_0's stance was planned for where it started, and it swung 8.2 cm
    towards the cup waiting at its pre-grasp and met it)."""
    from picksim.planner.pick.stance import StanceFailure

    episode = PickEpisode(build_world(SCENE, robot), "de-astar", 0, None, sway_m=AMPLITUDE_M)
    k = int(np.argmax(np.abs(np.sin(episode.sway.phase))))  # starts nearest an end of its line
    fruit = SCENE.fruit[k]
    asked = []

    def stance(target, *args, **kwargs):
        asked.append(target)
        return StanceFailure("stop here", 0, 0)

    monkeypatch.setattr(episode.planner, "stance", stance)
    for _ in range(200):  # under way
        episode.exec.step()
    out = episode.pick(fruit)
    assert out.reason.startswith("unreachable: stop here") and asked[0].name == fruit.name
    line = next(f for f in episode.others() if f.name == fruit.name)
    ends = np.add(line.pos, [line.sway, np.negative(line.sway)])
    planned = np.linalg.norm(ends - asked[0].pos, axis=1).max()
    started = np.linalg.norm(ends - fruit.pos, axis=1).max()
    assert planned == pytest.approx(AMPLITUDE_M, abs=1e-3)  # the middle
    assert started > 1.5 * AMPLITUDE_M  # where it started: near one end
