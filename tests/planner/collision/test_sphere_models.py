"""The compiled edge check skips samples a clearance proves valid (`sphere_models`): its
verdicts must be those of checking every sample, on the edges it skips on (base drives among
an orchard's trunks and branches) and on those it does not (turns with the arm out, arm
motions); and the speed bounds it skips by must bound how fast the robot's spheres move."""

import numpy as np
import pytest

from picksim.planner.collision.sphere_kinematics import sphere_positions
from picksim.planner.collision.sphere_models import (
    ADVANCE_BELOW_M,
    ADVANCE_FROM_SEGMENTS,
    _edge_speeds,
    models,
)
from picksim.planner.pick.pick_planner import PickPlanner
from picksim.scenes import generators


@pytest.fixture(scope="module")
def orchard(robot):
    scene = generators.generate("orchard", 4)
    planner = PickPlanner(robot, scene, "de-astar", 4)
    whole = planner.whole_body_checker(list(scene.fruit), None).arm_vs_world
    b = scene.base_start
    arm = planner.arm_checker(robot.configuration(b.x, b.y, b.yaw), list(scene.fruit), None)
    return scene, whole, arm


def _every_sample(checker, a, b, resolution):
    """The verdict of checking every sample, as the edge check places them."""
    out = np.empty(len(a), dtype=bool)
    for e in range(len(a)):
        n = max(1, int(np.ceil(np.max(np.abs(b[e] - a[e])) / resolution)))
        t = np.arange(n + 1) / n
        out[e] = checker.valid(a[e] + (b[e] - a[e]) * t[:, None]).all()
    return out


def _skipping(checker, a, b, resolution):
    """Which edges take the skipping path (long, and slow per sample)."""
    packed = checker._compiled().packed
    rates = models(*packed)[1][2]
    out = np.zeros(len(a), dtype=bool)
    for e in range(len(a)):
        n = max(1, int(np.ceil(np.max(np.abs(b[e] - a[e])) / resolution)))
        speeds = _edge_speeds(a[e], b[e], rates)
        rigid = speeds[:, 1].max() == 0.0
        out[e] = rigid and n >= ADVANCE_FROM_SEGMENTS and speeds.max() <= ADVANCE_BELOW_M * n
    return out


def _drives(robot, scene, rng, n):
    """Base drives of 0.1-3 m turning a little (a third of them more), the arm folded or
    reaching, from anywhere on the floor."""
    f = scene.floor
    a = np.tile(robot.configuration(0.0, 0.0, 0.0), (n, 1))
    a[:, 0] = rng.uniform(f.xmin, f.xmax, n)
    a[:, 1] = rng.uniform(f.ymin, f.ymax, n)
    a[:, 2] = rng.uniform(-np.pi, np.pi, n)
    a[n // 2 :, robot.arm_slice] = robot.reach_arm_q
    b = a.copy()
    heading = rng.uniform(-np.pi, np.pi, n)
    length = rng.uniform(0.1, 3.0, n)
    b[:, 0] += length * np.cos(heading)
    b[:, 1] += length * np.sin(heading)
    b[:, 2] += rng.uniform(-0.15, 0.15, n)
    b[: n // 3, 2] += rng.uniform(-0.6, 0.6, n // 3)  # turns: too fast at the arm to skip on
    return a, b


def test_base_drives_have_every_samples_verdict(robot, orchard):
    scene, whole, _ = orchard
    a, b = _drives(robot, scene, np.random.default_rng(0), 1500)
    for resolution in (0.01, 0.005):
        got = whole.edges_valid(a, b, resolution)
        assert np.array_equal(got, _every_sample(whole, a, b, resolution))
        skipping = _skipping(whole, a, b, resolution)
        ends_valid = whole.valid(a) & whole.valid(b)
        # the skipping path decides most of them, both ways
        assert skipping.mean() > 0.5
        assert (skipping & got).sum() > 100 and (skipping & ends_valid & ~got).sum() > 100


def test_arm_motions_have_every_samples_verdict(robot, orchard):
    """The arm moves relative to the base: every sample is checked (no skipping there)."""
    _, _, arm = orchard
    rng = np.random.default_rng(1)
    a = np.tile(robot.reach_arm_q, (2000, 1)) + rng.normal(0.0, 0.8, (2000, 6))
    b = a.copy()
    b[:1000, 3:] += rng.normal(0.0, 0.5, (1000, 3))  # the wrist only
    b[1000:] += rng.normal(0.0, 0.4, (1000, 6))
    for resolution in (0.005, 1 / 64):
        got = arm.edges_valid(a, b, resolution)
        assert np.array_equal(got, _every_sample(arm, a, b, resolution))
        assert not _skipping(arm, a, b, resolution).any()
        assert 0.1 < got.mean() < 0.9


@pytest.mark.parametrize("which", ["whole", "arm"])
def test_speed_bounds_bound_the_spheres(robot, orchard, which):
    """No sphere moves farther between two samples of an edge than the bound times their
    distance along it, and no two spheres' distance changes by more than the pair bound."""
    _, whole, arm = orchard
    checker = whole if which == "whole" else arm
    rng = np.random.default_rng(2)
    rates = models(*checker._compiled().packed)[1][2]
    for m, leaf in enumerate(_leaves(checker)):
        chain, spheres = leaf.robot.chain, leaf.robot.spheres
        lo, hi = np.maximum(chain.lower, -4.0), np.minimum(chain.upper, 4.0)
        for _ in range(200):
            a, b = rng.uniform(lo, hi), rng.uniform(lo, hi)
            if rng.random() < 0.5:  # only some joints move
                b = np.where(rng.random(len(a)) < 0.5, a, b)
            speeds = _edge_speeds(a, b, rates)[m]
            t = np.sort(rng.uniform(0.0, 1.0, 2))
            p = sphere_positions(chain, spheres, a + (b - a) * t[:, None])
            moved = np.linalg.norm(p[1] - p[0], axis=1).max()
            assert moved <= speeds[0] * (t[1] - t[0]) + 1e-12
            if len(leaf.groups.pairs) == 0:
                continue
            i, j = leaf.groups.order[leaf.groups.pairs].T  # back to the model's sphere order
            gaps = [np.linalg.norm(p[k][i] - p[k][j], axis=1) for k in range(2)]
            assert np.abs(gaps[1] - gaps[0]).max() <= speeds[1] * (t[1] - t[0]) + 1e-12


def _leaves(checker):
    """The sphere checkers of an AllOf in the order `packed_models` packs them."""
    out, todo = [], [checker]
    while todo:
        c = todo.pop(0)
        if hasattr(c, "checkers"):
            todo[:0] = list(c.checkers)
        else:
            out.append(c)
    return out
