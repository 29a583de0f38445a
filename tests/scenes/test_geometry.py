"""Signed distances and bounding boxes against brute force over dense surface samples."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from picksim.scenes.geometry import (
    aabb,
    quat_from_z_axis,
    quat_to_matrix,
    segment_pose,
    signed_distance,
)
from picksim.scenes.model import Primitive

N = 48  # samples per unit parameter; sets the brute force's resolution


def _grid(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    u, v = np.meshgrid(a, b)
    return u.ravel(), v.ravel()


def surface_samples(shape: str, size: tuple[float, ...]) -> tuple[np.ndarray, float]:
    """Dense points on the surface in the local frame, and the largest gap between neighbours."""
    t = np.linspace(-1.0, 1.0, N)
    if shape == "box":
        pts = []
        for axis in range(3):
            i, j = [k for k in range(3) if k != axis]
            u, v = _grid(t * size[i], t * size[j])
            for sign in (-1.0, 1.0):
                p = np.zeros((u.size, 3))
                p[:, i], p[:, j], p[:, axis] = u, v, sign * size[axis]
                pts.append(p)
        return np.vstack(pts), 2 * max(size) / (N - 1) * np.sqrt(2)
    angles = np.linspace(0.0, 2 * np.pi, 4 * N, endpoint=False)
    r = size[0]
    if shape == "sphere":
        az, el = _grid(angles, np.linspace(-np.pi / 2, np.pi / 2, 2 * N))
        pts = r * np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], 1)
        return pts, r * 2 * np.pi / (4 * N) * 2
    half = size[1]
    az, z = _grid(angles, t * half)
    side = np.stack([r * np.cos(az), r * np.sin(az), z], 1)
    gap = max(r * 2 * np.pi / (4 * N), 2 * half / (N - 1)) * np.sqrt(2)
    if shape == "capsule":
        az, el = _grid(angles, np.linspace(0.0, np.pi / 2, N))
        cap = r * np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], 1)
        top, bottom = cap + [0, 0, half], cap * [1, 1, -1] - [0, 0, half]
        return np.vstack([side, top, bottom]), max(gap, r * 2 * np.pi / (4 * N) * 2)
    az, rho = _grid(angles, np.linspace(0.0, r, N))
    disc = np.stack([rho * np.cos(az), rho * np.sin(az), np.zeros_like(az)], 1)
    caps = [disc + [0, 0, half], disc - [0, 0, half]]
    return np.vstack([side, *caps]), max(gap, r * 2 * np.pi / (4 * N) * 2, r / (N - 1) * 2)


def inside(shape: str, size: tuple[float, ...], q: np.ndarray) -> np.ndarray:
    """Membership test in the local frame, written independently of scenes.geometry."""
    if shape == "box":
        return np.all(np.abs(q) <= size, axis=1)
    if shape == "sphere":
        return np.linalg.norm(q, axis=1) <= size[0]
    rho = np.hypot(q[:, 0], q[:, 1])
    if shape == "cylinder":
        return (rho <= size[0]) & (np.abs(q[:, 2]) <= size[1])
    dz = np.maximum(np.abs(q[:, 2]) - size[1], 0.0)
    return np.hypot(rho, dz) <= size[0]


@st.composite
def primitives(draw: st.DrawFn) -> Primitive:
    shape = draw(st.sampled_from(["box", "sphere", "capsule", "cylinder"]))
    n = {"box": 3, "sphere": 1, "capsule": 2, "cylinder": 2}[shape]
    size = tuple(draw(st.floats(0.05, 1.0)) for _ in range(n))
    pos = tuple(draw(st.floats(-2.0, 2.0)) for _ in range(3))
    q = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(4)])
    if np.linalg.norm(q) < 0.1:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    q /= np.linalg.norm(q)
    return Primitive("p", shape, size, pos, tuple(q), "branch")


def world(p: Primitive, local: np.ndarray) -> np.ndarray:
    """Local points to world, with scipy's rotation (scalar-last) as an independent reference."""
    w, x, y, z = p.quat
    return Rotation.from_quat([x, y, z, w]).apply(local) + p.pos


def local(p: Primitive, points: np.ndarray) -> np.ndarray:
    w, x, y, z = p.quat
    return Rotation.from_quat([x, y, z, w]).inv().apply(points - np.asarray(p.pos))


@settings(max_examples=150, deadline=None)
@given(primitives(), st.integers(0, 2**32 - 1))
def test_signed_distance_matches_brute_force(p: Primitive, seed: int) -> None:
    rng = np.random.default_rng(seed)
    points = np.asarray(p.pos) + rng.uniform(-2.5, 2.5, size=(40, 3))
    samples, gap = surface_samples(p.shape, p.size)
    surface = world(p, samples)
    brute = np.linalg.norm(points[:, None] - surface[None], axis=2).min(axis=1)
    sd = signed_distance(points, p)
    assert sd.shape == (40,)
    # The nearest sample is at least as far as the true surface, and at most one gap farther.
    assert np.all(np.abs(sd) <= brute + 1e-9)
    assert np.all(np.abs(sd) >= brute - gap)
    inner = inside(p.shape, p.size, local(p, points))
    clear = np.abs(sd) > 1e-9
    assert np.array_equal((sd < 0)[clear], inner[clear])


@settings(max_examples=150, deadline=None)
@given(primitives())
def test_aabb_contains_the_surface_and_is_tight(p: Primitive) -> None:
    samples, gap = surface_samples(p.shape, p.size)
    surface = world(p, samples)
    lo, hi = aabb(p)
    assert np.all(surface >= lo - 1e-9) and np.all(surface <= hi + 1e-9)
    assert np.all(surface.min(axis=0) <= lo + gap) and np.all(surface.max(axis=0) >= hi - gap)


def test_signed_distance_exact_values() -> None:
    box = Primitive("b", "box", (1.0, 2.0, 3.0), (10.0, 0.0, 0.0))
    pts = np.array([[10.0, 0.0, 0.0], [12.0, 0.0, 0.0], [12.0, 3.0, 0.0], [10.5, 0.0, 0.0]])
    np.testing.assert_allclose(signed_distance(pts, box), [-1.0, 1.0, np.sqrt(2.0), -0.5])
    # A capsule lying along x (local z turned onto x) at height 1.
    quat = quat_from_z_axis(np.array([1.0, 0.0, 0.0]))
    capsule = Primitive("c", "capsule", (0.1, 0.5), (0.0, 0.0, 1.0), quat)
    pts = np.array([[0.4, 0.0, 1.3], [0.9, 0.0, 1.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(signed_distance(pts, capsule), [0.2, 0.3, -0.1], atol=1e-12)
    cylinder = Primitive("y", "cylinder", (0.5, 1.0), (0.0, 0.0, 0.0))
    pts = np.array([[0.0, 0.0, 1.5], [1.0, 0.0, 0.0], [0.8, 0.0, 1.4]])
    np.testing.assert_allclose(signed_distance(pts, cylinder), [0.5, 0.5, 0.5], atol=1e-12)


@settings(max_examples=100, deadline=None)
@given(primitives())
def test_quat_to_matrix_matches_scipy(p: Primitive) -> None:
    w, x, y, z = p.quat
    np.testing.assert_allclose(
        quat_to_matrix(p.quat), Rotation.from_quat([x, y, z, w]).as_matrix(), atol=1e-12
    )


@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3))
def test_quat_from_z_axis_turns_z_onto_the_axis(v: list[float]) -> None:
    axis = np.array(v)
    if np.linalg.norm(axis) < 1e-3:
        axis = np.array([0.0, 0.0, -1.0])  # also covers the antiparallel special case
    rot = quat_to_matrix(quat_from_z_axis(axis))
    np.testing.assert_allclose(rot[:, 2], axis / np.linalg.norm(axis), atol=1e-12)


def test_segment_pose_reproduces_the_endpoints() -> None:
    start, end = np.array([0.1, -0.2, 0.5]), np.array([0.6, 0.3, 0.9])
    pos, quat, half = segment_pose(start, end)
    axis = quat_to_matrix(quat)[:, 2]
    np.testing.assert_allclose(np.asarray(pos) - half * axis, start, atol=1e-12)
    np.testing.assert_allclose(np.asarray(pos) + half * axis, end, atol=1e-12)
