"""The way back with the fruit in the cup (`sim/episode/way_back.py`): checked with the fruit
where the cup holds it, a shorter line or an escape line or a step aside where the pull line
would bring it too close to the tree, and timed against the swaying neighbours."""

import dataclasses

import coal
import mujoco
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from picksim.planner.collision.coal_reference import coal_shape
from picksim.planner.collision.environment import (
    environment_from_primitives,
    points_clearance,
    quat_to_matrix,
)
from picksim.planner.pick.pick_planner import Payload, PickPlanner
from picksim.planner.pick.stance_search import RETREAT_CLEARANCE_M, RETREAT_END_CLEARANCE_M
from picksim.scenes.model import Primitive
from picksim.sim.episode.approach import (
    path_samples,
)
from picksim.sim.episode.pick_episode import FruitOutcome
from tests.sim.episode.held_fruit import (
    PULL_BACK_M,
    SCENE,
    box_at,
    held_way_back,
    reached_with_a_pull_line,
    tcp_of,
)


def test_a_retreat_that_would_drag_the_held_fruit_into_the_tree_takes_another_line(robot):
    """The pull line is checked before the cup takes the fruit, for the fruit where it hangs;
    a swaying fruit is taken off that place, and the rest of the line, run with the fruit in
    the cup, can pass a leaf (orchard seed 10202 at sway 0.02: apple_1_1_1 touched
    leaf_1_1_occ1 in the retreat). The retreat is checked with the fruit where the cup holds
    it: a line that drags it into something is not run; the line that is run keeps it clear."""
    episode, fruit, q, axis, line = reached_with_a_pull_line(robot)
    back = PULL_BACK_M
    nominal = episode.planner.held_payload(fruit)
    tcp = tcp_of(robot, q)
    on_axis = episode.planner.held_centers(q[None], nominal)[0]
    payload = Payload((0.015, 0.0, nominal.center[2]), nominal.radius)  # taken 15 mm off-centre
    way = episode._way_back(fruit, line, 0.0, 1.0, back, payload)
    assert way is not None and way.path is line  # nothing near: the pull line itself
    center = episode.planner.held_centers(q[None], payload)[0]
    side = (center - on_axis) / np.linalg.norm(center - on_axis)
    half = 0.02  # beside the held fruit's way back, 5 mm into it, clear of the arm's
    box = box_at(center - axis * 0.06 + side * (fruit.radius + half - 0.005), half, "leaf")
    ghost = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box))
    episode.planner = PickPlanner(robot, ghost, "de-astar", 0)
    planner = episode.planner
    assert planner.checked_line(q, tcp - axis * back, axis, episode.others(), fruit)[0] is not None
    assert not planner.way_back_clear(line[::-1], fruit, episode.others(), payload)
    way = episode._way_back(fruit, line, 0.0, 1.0, back, payload)
    assert way is not None and way.path is not line  # an escape line, clear with the fruit in it
    run = path_samples(way.path, way.start, way.end, 40)
    assert planner.way_back_clear(run[::-1], fruit, episode.others(), payload)
    gap = points_clearance(planner.held_centers(run, payload), environment_from_primitives([box]))
    assert np.all(gap - fruit.radius > 0.0)  # never touches the box


def test_a_held_fruit_that_starts_inside_one_thing_may_not_go_into_another(robot):
    """A held fruit may start its way back closer to something than RETREAT_CLEARANCE_M (a
    swaying neighbour's envelope, a board it rested on) and then must never come closer to
    that thing; how deep it starts in one thing licenses nothing about the others: orchard
    24101 at sway 0.03 (UR10), apple_1_2_1 hung 28 mm inside its neighbour's envelope, a way
    back that took it 7 mm into a leaf passed, and it touched the leaf in MuJoCo."""
    episode, fruit, q, line, payload, (start, end), back, side = held_way_back(robot)
    half = 0.02
    behind = box_at(start - back * (fruit.radius + half - 0.01), half, "neighbour")  # 10 mm in
    middle = 0.5 * (start + end)  # a leaf the middle of the way back runs 3 mm into
    at = middle + side * (fruit.radius + 0.005 - 0.003)
    leaf = Primitive("leaf", "sphere", (0.005,), tuple(float(x) for x in at), kind="leaf")

    def clear(*boxes):
        scene = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, *boxes))
        planner = PickPlanner(robot, scene, "de-astar", 0)
        return planner.way_back_clear(line[::-1], fruit, episode.others(), payload)

    assert clear(behind)  # it leaves what it starts inside
    assert not clear(leaf)
    assert not clear(behind, leaf)


def test_the_held_fruit_is_judged_at_its_true_distance_beside_an_edge(robot):
    """The way back is judged at the held fruit's exact distances (coal's): against the
    planning world, whose boxes are grown by its margin with square edges, a fruit beside an
    edge was put up to 6 mm closer than it is, and a way back 5 mm clear of a leaf's edge
    was refused (orchard 10700 at sway 0.04, apple_0_2_0: its way back was let through only
    because it hung 4 mm inside a leaf in that measure, 3.8 mm clear of it in MuJoCo)."""
    episode, fruit, q, line, payload, (start, end), back, side = held_way_back(robot)
    up = np.cross(back, side)
    middle, h = 0.5 * (start + end), 0.01
    rotation = np.column_stack([side, up, back])
    quat = tuple(float(x) for x in Rotation.from_matrix(rotation).as_quat(scalar_first=True))
    centers = episode.planner.held_centers(path_samples(line, 0.0, 1.0, 200), payload)

    def clear_of_an_edge(gap):  # a leaf's edge along the way back, `gap` from the fruit
        near_edge = middle + (side + up) / np.sqrt(2) * (fruit.radius + gap)
        at = tuple(float(x) for x in near_edge + h * (side + up))
        leaf = Primitive("leaf", "box", (h, h, h), at, quat, kind="leaf")
        true = min(_coal_gap(c, fruit.radius, leaf) for c in centers)
        assert true == pytest.approx(gap, abs=5e-4)  # coal: the edge is where it is meant
        scene = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, leaf))
        planner = PickPlanner(robot, scene, "de-astar", 0)
        return planner.way_back_clear(line[::-1], fruit, episode.others(), payload)

    assert clear_of_an_edge(0.005)
    assert not clear_of_an_edge(0.001)  # under RETREAT_CLEARANCE_M


def _coal_gap(center: np.ndarray, radius: float, primitive: Primitive) -> float:
    ball = coal.Sphere(radius)
    here = coal.Transform3s(np.eye(3), np.asarray(center, float))
    there = coal.Transform3s(quat_to_matrix(primitive.quat), np.asarray(primitive.pos, float))
    return coal.distance(ball, here, coal_shape(primitive), there, coal.DistanceRequest(),
                         coal.DistanceResult())  # fmt: skip


def test_a_held_fruit_near_something_may_graze_past_it_but_never_into_it(robot):
    """A held fruit that starts its way back within RETREAT_CLEARANCE_M of something may come
    up to RETREAT_GRAZE_M closer to it, never touching it (shelf 24400 at sway 0.06:
    orange_1_1_1 rested 0.8 mm over its board, its one way back dipped to 0.02 mm over the
    board's front edge, and the fruit was let go for it)."""
    episode, fruit, q, line, payload, (start, end), back, side = held_way_back(robot)
    rho = 0.005  # a small leaf beside the way: `hang` from the fruit at the start, `least` on

    def clear(hang, least):
        across = fruit.radius + rho + least
        along = np.sqrt((fruit.radius + rho + hang) ** 2 - across**2)
        at = tuple(float(x) for x in start + back * along + side * across)
        leaf = Primitive("leaf", "sphere", (rho,), at, kind="leaf")
        scene = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, leaf))
        planner = PickPlanner(robot, scene, "de-astar", 0)
        return planner.way_back_clear(line[::-1], fruit, episode.others(), payload)

    assert clear(0.0012, 0.0005)  # 0.7 mm closer, still clear
    assert not clear(0.0015, 0.0001)  # 1.4 mm closer
    assert not clear(0.0008, -0.0002)  # into it


def test_a_pull_line_whose_end_is_not_clear_is_run_as_far_as_clears_the_fruit(robot):
    """A pull line that keeps the held fruit clear all the way but ends too close to a
    leaf (under RETREAT_END_CLEARANCE_M) is run part of the way, to where the fruit is clear:
    orchard 20017 at sway 0.04, apple_0_0_1 kept 9 mm or more along its whole line, 19 mm at
    0.6 of it, and was let go for the 9 mm at its end. The way taken is the pull line, and it
    ends clear of the leaf."""
    episode, fruit, q, line, payload, (start, end), back, side = held_way_back(robot)
    half = 0.02  # a leaf 5 mm beside where the held fruit's way back ends
    box = box_at(end + side * (fruit.radius + half + 0.005), half, "leaf")
    ghost = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, box))
    episode.planner = PickPlanner(robot, ghost, "de-astar", 0)
    planner, hanging = episode.planner, episode.others()
    assert not planner.way_back_clear(line[::-1], fruit, hanging, payload)  # its end: 5 mm
    way = episode._way_back(fruit, line, 0.0, 1.0, PULL_BACK_M, payload)
    assert way is not None and way.path is line and 0.0 < way.end < 1.0, way
    run = path_samples(way.path, way.start, way.end, 40)
    assert planner.way_back_clear(run[::-1], fruit, hanging, payload)
    gap = points_clearance(planner.held_centers(run, payload), environment_from_primitives([box]))
    assert gap[-1] - fruit.radius >= RETREAT_END_CLEARANCE_M  # ends clear, short of the leaf


def _plate(point, normal, along, half_along, half_wide, half_thick):
    """A box whose near face is centred on `point`, facing `normal`, long in `along`."""
    n = normal / np.linalg.norm(normal)
    a = along - np.dot(along, n) * n
    a /= np.linalg.norm(a)
    rot = np.column_stack([a, n, np.cross(a, n)])  # the box's x, y (thin), z
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    center = np.asarray(point) - n * half_thick
    size = (half_along, half_thick, half_wide)
    return Primitive("branch", "box", size, tuple(map(float, center)), tuple(map(float, quat)))


def test_a_held_fruit_with_no_straight_way_back_steps_aside_first(robot, monkeypatch):
    """A branch runs beside the held fruit's way back, 7.6 mm from it and clear of the cup:
    the pull line, and every part of it, ends under RETREAT_END_CLEARANCE_M from the branch,
    and is refused. Orchard 20013 at sway 0.04: apple_0_0_0 lay 0.9 mm into a leaf
    its pull line went 8 mm deeper into; each escape line ran the wrist into a branch on the
    other side, or the fruit back into the leaf, and the fruit was let go ("no way back").
    With the escape lines blocked (taken away here), the cup steps aside (STEP_OFF_M) and
    then backs out parallel to the pull line: the fruit keeps clear, and the arm too."""
    episode, fruit, q, line, payload, (start, end), back, side = held_way_back(robot)
    branch = _plate(start + back * 0.055 - side * 0.046, side, back, 0.035, 0.04, 0.005)
    ghost = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, branch))
    episode.planner = PickPlanner(robot, ghost, "de-astar", 0)
    planner, hanging = episode.planner, episode.others()
    beside = environment_from_primitives([branch])
    gap = points_clearance(planner.held_centers(line, payload), beside) - payload.radius
    assert gap[0] >= RETREAT_END_CLEARANCE_M and 0.005 < gap[3:].max() < RETREAT_END_CLEARANCE_M
    assert not planner.way_back_clear(line[::-1], fruit, hanging, payload)
    arm = robot.arm_slice
    checker = planner.arm_checker(q, hanging, fruit)
    assert np.all(checker.valid(line[:, arm]))  # the cup itself would pass
    monkeypatch.setattr(episode, "_escape_directions", lambda *args: [])
    way = episode._way_back(fruit, line, 0.0, 1.0, PULL_BACK_M, payload)
    assert way is not None and way.path is not line and "aside" in way.along, way
    run = path_samples(way.path, way.start, way.end, 60)
    assert planner.way_back_clear(run[::-1], fruit, hanging, payload)
    gap = points_clearance(planner.held_centers(run, payload), beside) - payload.radius
    assert gap.min() >= RETREAT_CLEARANCE_M - 1e-4 and gap[-1] >= RETREAT_END_CLEARANCE_M, gap
    assert np.all(checker.valid(run[:, arm]))
    # Where no line back passes from the step's end (trellis 22106 at sway 0.04: tomato_0_0's
    # arm would fold into itself), the step alone is taken, its end clear of the branch.
    lines = planner.checked_line

    def from_here(q0, *args, **kwargs):
        return lines(q0, *args, **kwargs) if np.array_equal(q0, q) else (None, "refused")

    monkeypatch.setattr(planner, "checked_line", from_here)
    way = episode._way_back(fruit, line, 0.0, 1.0, PULL_BACK_M, payload)
    assert way is not None and way.along.endswith(
        "cm aside (the pull line would bring the held fruit too close to the tree)"
    ), way
    run = path_samples(way.path, way.start, way.end, 60)
    assert planner.way_back_clear(run[::-1], fruit, hanging, payload)
    assert np.all(checker.valid(run[:, arm]))


def test_the_escape_lines_hold_the_way_the_cup_points(robot):
    """A pull line that is the approach reversed, where the approach was re-aimed at a swaying
    fruit, runs off the cup's axis; every other way back holds the axis as the cup has it
    (trellis 22106 at sway 0.04: tomato_0_0's escape lines were held at the pull line's
    direction, each turned the wrist 0.7-0.9 rad at once and was refused)."""
    episode, fruit, q, line, payload, _, back, side = held_way_back(robot)
    tcp, cup = tcp_of(robot, q), robot.tcp_pose(q).rotation[:, 2]
    oblique, why = episode.planner.checked_line(
        q, tcp + back * 0.09 + side * 0.04, cup, episode.others(), fruit
    )  # the cup backs out 24 degrees off its axis
    assert oblique is not None, why
    ways = list(episode._ways_back(fruit, oblique, 0.0, 1.0, PULL_BACK_M, payload))
    assert ways[0].path is oblique and any("escape line" in w.along for w in ways), ways
    for way in ways:
        axes = [robot.tcp_pose(qk).rotation[:, 2] for qk in way.path]
        assert np.degrees(np.arccos(np.clip(np.dot(axes, cup), -1, 1))).max() < 0.1, way.along


def test_a_retreat_with_no_way_back_yet_holds_still_and_looks_again(robot, monkeypatch):
    """Just after the stem's release the arm and the fruit in the cup are still settling: no
    way back may keep the fruit clear at once, and one does a moment later (orchard 10704 at
    sway 0.04: apple_0_0_0, an escape line 0.1 s later; the fruit used to be let go there).
    The arm holds still and looks again (RETREAT_WAIT_S); with none at all, the retreat fails
    after the wait and says so."""
    from picksim.sim.episode import way_back
    from picksim.sim.episode.near_fruit import CHASE_POLL_S
    from picksim.sim.episode.way_back import RETREAT_WAIT_S

    episode, fruit, q, _, line = reached_with_a_pull_line(robot)
    payload = episode.planner.held_payload(fruit)
    real = way_back.WayBackMotions._way_back
    calls, events = [], []
    monkeypatch.setattr(episode, "_event", lambda text, level="INFO": events.append(text))

    def none_at_first(*args):
        calls.append(float(episode.data.time))
        return None if len(calls) <= 2 else real(episode, *args)

    monkeypatch.setattr(episode, "_way_back", none_at_first)
    assert episode._retreat(fruit, line, 0.0, PULL_BACK_M, payload, FruitOutcome("x"), True) == ""
    assert len(calls) == 3 and calls[2] - calls[0] >= 2 * CHASE_POLL_S - 1e-9
    assert any("a way back after holding still 0.2 s" in e for e in events), events
    assert np.abs(episode.exec.q() - q).max() > 0.01  # it then backed out

    monkeypatch.setattr(episode, "_way_back", lambda *args: None)
    t0 = float(episode.data.time)
    why = episode._retreat(fruit, line, 0.0, PULL_BACK_M, payload, FruitOutcome("x"), True)
    assert why.startswith("retreat: no way back") and f"{RETREAT_WAIT_S:.1f} s" in why
    assert float(episode.data.time) - t0 >= RETREAT_WAIT_S - 1e-9


class _ScriptedSway:
    """A sway driver whose one moving fruit (index k) follows `track(seconds since t0)`; every
    other fruit hangs still. The prediction (`ahead`) is the track itself: what a retreat
    must keep the held fruit clear of."""

    def __init__(self, episode, k: int, t0: float, track) -> None:
        self.active, self.eq_ids = True, episode.sway.eq_ids
        self.k, self.t0, self.track = k, t0, track

    def envelope(self, k, t, pos):
        return np.asarray(pos, dtype=float), np.zeros(3)

    def ahead(self, k, t, pos, later_s):
        if k != self.k:
            return np.repeat(np.asarray(pos, dtype=float)[None], len(later_s), axis=0)
        return np.array([self.track(t + s - self.t0) for s in np.asarray(later_s)])


def _retreat_past(robot, monkeypatch, track_at, pull_line_only=False):
    """Run a retreat along the PULL_BACK_M pull line with SCENE.fruit[1] following
    `track_at(mid, end, side)` (mid, end: where the held fruit is halfway and at the end of
    the pull line; side: a unit vector across it); return the least distance between the held
    fruit, where MuJoCo's joints put it each step, and that track, less both radii, and the
    episode's events."""
    episode, fruit, q, _, line = reached_with_a_pull_line(robot)
    payload = episode.planner.held_payload(fruit)
    start, mid, end = episode.planner.held_centers(path_samples(line, 0.0, 1.0, 3), payload)
    back = (end - start) / np.linalg.norm(end - start)
    side = np.cross(back, (0.0, 0.0, 1.0))
    side /= np.linalg.norm(side)
    track = track_at(mid, end, side)
    neighbour = SCENE.fruit[1]
    t0 = float(episode.data.time)
    episode.sway = _ScriptedSway(episode, 1, t0, track)
    events, steps = [], []
    monkeypatch.setattr(episode, "_event", lambda text, level="INFO": events.append(text))
    if pull_line_only:
        from picksim.sim.episode.way_back import WayBack

        only = WayBack(line, 0.0, 1.0, "along the pull line", PULL_BACK_M)
        monkeypatch.setattr(episode, "_ways_back", lambda *args: iter([only]))
    episode.exec.hooks.append(lambda data: steps.append((float(data.time), episode.exec.q())))
    assert episode._retreat(fruit, line, 0.0, PULL_BACK_M, payload, FruitOutcome("x"), True) == ""
    times = np.array([t for t, _ in steps])
    held = episode.planner.held_centers(np.array([q for _, q in steps]), payload)
    apart = [np.linalg.norm(h - track(t - t0)) for t, h in zip(times, held, strict=True)]
    return min(apart) - payload.radius - neighbour.radius, events


def test_a_retreat_leaves_before_a_swaying_neighbour_crosses_its_way(robot, monkeypatch):
    """The held fruit may start its way back inside a swaying neighbour's envelope (the
    planning world only keeps it no closer to the envelope than it hung), and the neighbour
    can swing into it there: orchard 10717 at sway 0.04, apple_1_1_1 met apple_1_1_0 0.3 s
    into its retreat. The way back is timed against where the swaying fruit are predicted to
    be: here a neighbour crosses the pull line's middle 0.45 s on, when the retreat at
    RETREAT_SPEED_MPS would be there; the way taken (the same line, faster) keeps the fruit
    clear of it in MuJoCo."""

    def crossing(mid, end, side):
        return lambda tau: mid + side * (0.07 + 0.3 * abs(tau - 0.45))

    gap, events = _retreat_past(robot, monkeypatch, crossing)
    assert gap > 0.0, events
    assert any("along the pull line at 0.25 m/s" in e for e in events), events


def test_a_retreat_holds_still_while_a_swaying_neighbour_is_parked_in_its_way(robot, monkeypatch):
    """A neighbour that sits across the end of the only way back for 0.5 s, then swings off:
    backing out at once (at either speed) would meet it; holding the fruit still where it is
    keeps clear, so the arm holds still, then backs out once the way is predicted clear."""

    def parked(mid, end, side):
        back = (end - mid) / np.linalg.norm(end - mid)
        there = end + back * 0.01 + side * 0.055
        return lambda tau: there if tau < 0.5 else there + side

    gap, events = _retreat_past(robot, monkeypatch, parked, pull_line_only=True)
    assert gap > 0.0, events
    assert any("a way back after holding still" in e for e in events), events


def test_an_arm_left_inside_the_planning_margin_escapes_along_lines_that_leave_it(robot):
    """The approach's re-aims at a swaying fruit can leave the cup within OBSTACLE_MARGIN_M of
    a leaf (orchard 20003 at sway 0.04: apple_0_3_0's cup 3.2 mm inside it, 11.8 mm from the
    leaf), and then every line out was refused at its first step and the fruit let go. A way
    back (`escape`) may start inside the margin, if it never goes deeper and ends out of it;
    a line deeper in is refused still, and without `escape` so is every line."""
    episode, fruit, q, line, payload, _, back, side = held_way_back(robot)
    tcp, cup, arm = tcp_of(robot, q), robot.tcp_pose(q).rotation[:, 2], robot.arm_slice
    near, far = 0.0, 0.2  # where a leaf beside the cup puts it 3-8 mm inside the margin
    for _ in range(30):
        mid = 0.5 * (near + far)
        leaf = box_at(tcp + side * mid, 0.02, "leaf")
        ghost = dataclasses.replace(SCENE, primitives=(*SCENE.primitives, leaf))
        planner = PickPlanner(robot, ghost, "de-astar", 0)
        inside = float(planner.arm_checker(q, episode.others(), fruit).clearance(q[arm][None])[0])
        if -0.008 < inside < -0.003:
            break
        near, far = (mid, far) if inside < -0.0055 else (near, mid)
    assert -0.008 < inside < -0.003, inside
    hanging = episode.others()
    away, toward = tcp - side * 0.04, tcp + side * 0.005
    assert planner.checked_line(q, away, cup, hanging, fruit)[0] is None
    out, why = planner.checked_line(q, away, cup, hanging, fruit, escape=True)
    assert out is not None, why
    checker = planner.arm_checker(q, hanging, fruit)
    assert checker.valid(out[-1:, arm])[0] and checker.clearance(out[:, arm]).min() >= inside - 1e-4
    assert planner.checked_line(q, toward, cup, hanging, fruit, escape=True)[0] is None
