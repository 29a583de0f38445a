"""Sphere distance kernels against coal, pair selection, grouping, obstacle packing."""

import coal
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from picksim.planner.collision.environment import (
    KIND_CODES,
    environment_from_primitives,
    quat_to_matrix,
)
from picksim.planner.collision.sphere_collision import (
    group_spheres,
    local_distance,
    local_hit,
    obstacle_distance,
    self_pairs,
)
from picksim.planner.collision.sphere_kinematics import Spheres
from picksim.planner.collision.sphere_robot import excluded_link_pairs
from picksim.scenes.model import Primitive

SHAPES = {
    "box": ((0.3, 0.05, 0.2), lambda s: coal.Box(*(2 * np.array(s)))),
    "sphere": ((0.15,), lambda s: coal.Sphere(s[0])),
    "capsule": ((0.07, 0.25), lambda s: coal.Capsule(s[0], 2 * s[1])),
    "cylinder": ((0.1, 0.3), lambda s: coal.Cylinder(s[0], 2 * s[1])),
}


def cylinder_depth(local: np.ndarray, radius: float, half: float) -> float:
    """Exact signed distance of a point inside a cylinder: to its nearest face."""
    return -min(radius - np.hypot(local[0], local[1]), half - abs(local[2]))


@pytest.mark.parametrize("shape", sorted(SHAPES))
def test_sphere_distance_matches_coal_inside_and_out(shape):
    """Exact wherever coal is; coal's sphere-cylinder depth with the centre inside the cylinder is
    not the exact signed distance, so there the reference is the nearest face."""
    size, make = SHAPES[shape]
    rng = np.random.default_rng(11)
    quat = rng.normal(size=4)
    prim = Primitive("o", shape, size, (0.2, -0.1, 0.4), tuple(quat / np.linalg.norm(quat)))
    env = environment_from_primitives([prim])
    placement = coal.Transform3s(quat_to_matrix(prim.quat), np.array(prim.pos))
    centres = np.array(prim.pos) + rng.uniform(-0.5, 0.5, (300, 3))
    radii = rng.uniform(0.005, 0.1, 300)
    penetrating = 0
    for i, (c, r) in enumerate(zip(centres, radii)):
        ours = obstacle_distance(centres, i, 0, *env_arrays(env)) - r
        result = coal.DistanceResult()
        coal.distance(
            coal.Sphere(r), coal.Transform3s(np.eye(3), c), make(size), placement,
            coal.DistanceRequest(), result,
        )  # fmt: skip
        local = quat_to_matrix(prim.quat).T @ (c - np.array(prim.pos))
        expected = result.min_distance
        if shape == "cylinder" and abs(local[2]) < size[1] and np.hypot(*local[:2]) < size[0]:
            expected = cylinder_depth(local, *size) - r
        assert ours == pytest.approx(expected, abs=1e-9)
        penetrating += ours < 0
    assert 10 < penetrating < 290  # both sides were exercised


def env_arrays(env):
    return env.kinds, env.positions, env.rotations, env.sizes


coordinate = st.floats(-0.6, 0.6, allow_nan=False)


@settings(max_examples=300, deadline=None)
@given(
    st.sampled_from(sorted(KIND_CODES.values())),
    coordinate,
    coordinate,
    coordinate,
    st.floats(0.001, 0.3),
)
def test_hit_is_distance_below_reach(kind, x, y, z, reach):
    s0, s1, s2 = 0.2, 0.1, 0.3
    d = local_distance(x, y, z, kind, s0, s1, s2)
    if abs(d - reach) > 1e-9:
        assert local_hit(x, y, z, kind, s0, s1, s2, reach) == (d < reach)


def toy_spheres() -> Spheres:
    """Three links on joints 0, 1, 1 (links b and c are rigidly attached to each other)."""
    return Spheres(
        link_names=("a", "b", "c"),
        link=np.array([0, 0, 1, 1, 2, 2, 2]),
        joint=np.array([0, 0, 1, 1, 1, 1, 1]),
        centers=np.arange(21, dtype=float).reshape(7, 3) / 10,
        radii=np.full(7, 0.05),
    )


def test_self_pairs_skip_same_joint_and_excluded_links():
    spheres = toy_spheres()
    pairs = self_pairs(spheres, set())
    assert len(pairs) == 2 * 5  # a's two spheres with each of the five on joint 1
    pairs = self_pairs(spheres, {frozenset(("a", "c"))})
    assert {tuple(p) for p in pairs} == {(0, 2), (0, 3), (1, 2), (1, 3)}


def test_groups_bound_their_spheres_and_bucket_every_pair_once():
    spheres = toy_spheres()
    pairs = self_pairs(spheres, set())
    groups = group_spheres(spheres, pairs, max_group=2)
    starts = groups.group_start
    assert np.all(np.diff(starts) <= 2) and starts[-1] == len(spheres)
    for g in range(len(starts) - 1):
        members = slice(starts[g], starts[g + 1])
        assert np.all(groups.joint[members] == groups.bound_joint[g])
        gap = np.linalg.norm(groups.centers[members] - groups.bound_centers[g], axis=1)
        assert np.all(gap + groups.radii[members] <= groups.bound_radii[g] + 1e-12)
    seen = set()
    for k, (ga, gb) in enumerate(groups.group_pairs):
        for i, j in groups.pairs[groups.pair_start[k] : groups.pair_start[k + 1]]:
            assert starts[ga] <= i < starts[ga + 1] and starts[gb] <= j < starts[gb + 1]
            seen.add(frozenset(groups.order[[i, j]]))
    assert seen == {frozenset(p) for p in pairs}


def test_quaternion_matches_pinocchio():
    q = np.array([0.3, -0.2, 0.9, 0.1])
    w, x, y, z = q / np.linalg.norm(q)
    expected = pin.Quaternion(w, x, y, z).toRotationMatrix()
    np.testing.assert_allclose(quat_to_matrix(q), expected, atol=1e-12)


@pytest.mark.parametrize(
    "prim, message",
    [
        (Primitive("p", "cone", (1.0,), (0, 0, 0)), "unknown shape"),
        (Primitive("p", "box", (1.0, 2.0), (0, 0, 0)), "needs 3"),
        (Primitive("p", "sphere", (-1.0,), (0, 0, 0)), "needs 1"),
        (Primitive("p", "sphere", (1.0,), (0, float("nan"), 0)), "position"),
        (Primitive("p", "sphere", (1.0,), (0, 0, 0), (0, 0, 0, 0)), "quaternion"),
    ],
)
def test_malformed_obstacles_are_value_errors(prim, message):
    with pytest.raises(ValueError, match=message):
        environment_from_primitives([prim])


def test_ignore_pairs_must_name_model_links(tmp_path):
    model = pin.Model()
    with pytest.raises(ValueError, match="not in the model"):
        excluded_link_pairs(model, None, [("universe", "ghost")])
    with pytest.raises(ValueError, match="SRDF not found"):
        excluded_link_pairs(model, tmp_path / "missing.srdf", [])
    assert excluded_link_pairs(model, None, [("universe", "universe")]) == {
        frozenset(("universe",))
    }
