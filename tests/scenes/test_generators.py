"""Generated scenes: registry, params, determinism, clearances, robot envelope, aisles, reach."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import CASES, PICKING, SEEDS

from picksim.scenes import GENERATORS, Scene, aabb, generate, signed_distance
from picksim.scenes.io import dumps_scene
from picksim.scenes.validate import SceneError

# The robot at its start pose, as the brief gives it: a cylinder of radius 0.55 m up to 1.5 m
# around the base, which everything must clear by 0.15 m.
KEEP_OUT_RADIUS = 0.55 + 0.15
KEEP_OUT_TOP = 1.5 + 0.15
SHOULDER_HEIGHT = 0.69
SHOULDER_OFFSET = 0.15
REACH = 0.9


def boxes(scene: Scene) -> list[tuple[str, np.ndarray, np.ndarray]]:
    """(name, lo, hi) of every obstacle and bin."""
    out = [(p.name, *aabb(p)) for p in scene.primitives]
    for b in scene.bins:
        lo, hi = np.subtract(b.pos, b.half_extents), np.add(b.pos, b.half_extents)
        out.append((b.name, lo, hi))
    return out


def test_registry_lists_the_five_generators() -> None:
    assert list(GENERATORS) == ["orchard", "trellis", "shelf", "mountain", "urban"]


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: generate("volcano", 0), "unknown scene generator 'volcano'"),
        (lambda: generate("orchard", -1), "orchard: seed must be an integer >= 0"),
        (lambda: generate("orchard", 0, trees=3), "orchard: unknown parameter 'trees'"),
        (lambda: generate("orchard", 0, rows=2.5), "orchard: parameter 'rows' must be int"),
        (lambda: generate("orchard", 0, rows=True), "orchard: parameter 'rows' must be int"),
        (lambda: generate("shelf", 0, depth="deep"), "shelf: parameter 'depth' must be float"),
        (lambda: generate("urban", 0, blocks=-1), "urban: parameter 'blocks' must be >= 0"),
    ],
)
def test_bad_requests_raise_scene_errors(call, message: str) -> None:
    with pytest.raises(SceneError, match=f"^{message}"):
        call()


@pytest.mark.parametrize("name, seed", CASES)
def test_provenance_is_recorded(scene_of, name: str, seed: int) -> None:
    scene = scene_of(name, seed)
    assert scene.generator == name and scene.seed == seed and scene.name == f"{name}-{seed}"
    keys = [k for k, _ in scene.params]
    assert keys == sorted(keys) and keys  # every parameter, defaults included, in order
    assert generate(name, seed, **dict(scene.params)) == scene


def test_given_params_change_the_scene_and_are_recorded() -> None:
    scene = generate("orchard", 0, rows=3, trees_per_row=2)
    assert scene.param("rows") == 3 and scene.param("trees_per_row") == 2
    assert {p.name for p in scene.primitives if p.kind == "trunk"} == {
        f"trunk_{r}_{c}" for r in range(3) for c in range(2)
    }
    # An int for a float parameter is the same scene, byte for byte.
    assert dumps_scene(generate("orchard", 0, row_spacing=3)) == dumps_scene(generate("orchard", 0))


def test_generation_ignores_the_global_random_state() -> None:
    # Seeding the legacy global state on purpose: generators must not read it.
    np.random.seed(1)  # noqa: NPY002
    first = dumps_scene(generate("trellis", 3))
    np.random.seed(2)  # noqa: NPY002
    assert dumps_scene(generate("trellis", 3)) == first


def test_default_scene_is_a_modest_orchard(scene_of) -> None:
    scene = scene_of("orchard", 0)
    rows = {round(p.pos[1], 6) for p in scene.primitives if p.kind == "trunk"}
    assert len(rows) == 2
    assert sum(p.kind == "trunk" for p in scene.primitives) == 8
    assert 10 <= len(scene.fruit) <= 20
    assert {"trunk", "branch", "leaf"} <= {p.kind for p in scene.primitives}


@pytest.mark.parametrize("name, seed", CASES)
def test_fruit_never_touch_obstacles_or_each_other(scene_of, name: str, seed: int) -> None:
    scene = scene_of(name, seed)
    if not scene.fruit:
        return
    centres = np.array([f.pos for f in scene.fruit])
    radii = np.array([f.radius for f in scene.fruit])
    for p in scene.primitives:
        gap = signed_distance(centres, p) - radii
        assert gap.min() > 0.0, (p.name, gap.min())
    gaps = np.linalg.norm(centres[:, None] - centres[None], axis=2) - radii[:, None] - radii
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > 0.0
    for b in scene.bins:  # bins are solid to the robot; no fruit inside one
        inside = np.all(np.abs(centres - b.pos) < np.add(b.half_extents, radii[:, None]), axis=1)
        assert not inside.any()


# Cramped parameters, where the layout's rules (not the defaults' roomy spacing) keep things clear.
CRAMPED = [
    ("orchard", {"row_spacing": 1.6, "tree_spacing": 1.0}),
    ("trellis", {"aisle_width": 0.6}),
    ("shelf", {"aisle_width": 0.8, "depth": 0.6}),
    ("urban", {"street_width": 0.3, "building_fraction": 1.0}),
]


def scenes_to_check(scene_of) -> list[Scene]:
    cramped = [generate(n, seed, **p) for n, p in CRAMPED for seed in SEEDS]
    return [scene_of(n, s) for n, s in CASES] + cramped


def test_floor_bounds_contain_everything(scene_of) -> None:
    for scene in scenes_to_check(scene_of):
        check_floor_bounds(scene)


def check_floor_bounds(scene: Scene) -> None:
    f = scene.floor
    for label, lo, hi in boxes(scene):
        inside = f.xmin <= lo[0] and hi[0] <= f.xmax and f.ymin <= lo[1] and hi[1] <= f.ymax
        assert inside, (scene.name, label)
    for fruit in scene.fruit:
        x, y, _ = fruit.pos
        r = fruit.radius
        assert f.xmin <= x - r and x + r <= f.xmax and f.ymin <= y - r and y + r <= f.ymax
    for x, y in [
        (scene.base_start.x, scene.base_start.y),
        *([scene.goal[:2]] if scene.goal else []),
    ]:
        assert f.xmin <= x <= f.xmax and f.ymin <= y <= f.ymax


def test_nothing_within_the_robot_envelope_at_the_start(scene_of) -> None:
    for scene in scenes_to_check(scene_of):
        check_envelope(scene)


def check_envelope(scene: Scene) -> None:
    start = np.array([scene.base_start.x, scene.base_start.y])
    for label, lo, hi in boxes(scene):
        if lo[2] < KEEP_OUT_TOP:
            gap = np.linalg.norm(start - np.clip(start, lo[:2], hi[:2]))
            assert gap >= KEEP_OUT_RADIUS, (scene.name, label, gap)
    for fruit in scene.fruit:
        assert math.dist(start, fruit.pos[:2]) - fruit.radius >= KEEP_OUT_RADIUS, fruit.name
    if scene.terrain is not None:
        heights = np.asarray(scene.terrain.heights)
        rows, cols = np.indices(heights.shape) * scene.terrain.resolution
        near = np.hypot(cols + scene.terrain.origin[0] - start[0], rows - start[1]) < 1.0
        assert np.all(heights[near] == 0.0)


@pytest.mark.parametrize("name, seed", [(n, s) for n, s in CASES if n in PICKING])
def test_fruit_look_like_fruit(scene_of, name: str, seed: int) -> None:
    scene = scene_of(name, seed)
    assert len(scene.fruit) >= 10
    for f in scene.fruit:
        assert 0.03 <= f.radius <= 0.05 and 0.1 <= f.mass_kg <= 0.2, f
        stem = np.subtract(f.stem_anchor, f.pos)
        if name == "shelf":  # lying on a board, held from just underneath, easy to lift
            assert stem[:2].tolist() == [0.0, 0.0] and -f.radius - 0.01 < stem[2] < -f.radius
            assert 0 < f.detach_force_n <= 5
        else:  # hanging on a 2-4 cm stem
            assert stem[:2].tolist() == [0.0, 0.0]
            assert f.radius + 0.02 <= stem[2] <= f.radius + 0.04 + 1e-9
            assert 3 <= f.detach_force_n <= 20
            assert 0.4 <= f.pos[2] <= (1.6 if name == "orchard" else 1.8)


def aisle_free(scene: Scene, y: float, half_width: float) -> bool:
    """Whether a straight lane along x at `y` is clear of everything below the keep-out top."""
    f = scene.floor
    lane_lo = np.array([f.xmin, y - half_width])
    lane_hi = np.array([f.xmax, y + half_width])
    return not any(
        lo[2] < KEEP_OUT_TOP and np.all(lo[:2] < lane_hi) and np.all(hi[:2] > lane_lo)
        for _, lo, hi in boxes(scene)
    )


@pytest.mark.parametrize("name", PICKING)
@pytest.mark.parametrize("seed", SEEDS)
def test_the_start_aisle_is_open_for_the_base(scene_of, name: str, seed: int) -> None:
    """The base (0.50 m wide) can drive straight down the aisle it starts in, with margin."""
    scene = scene_of(name, seed)
    assert aisle_free(scene, scene.base_start.y, 0.35)


@pytest.mark.parametrize("seed", SEEDS)
def test_trellis_aisles_are_narrow(scene_of, seed: int) -> None:
    scene = scene_of("trellis", seed)
    y = scene.base_start.y
    widths = [w for w in np.arange(0.2, 1.6, 0.01) if aisle_free(scene, y, w / 2)]
    assert 1.0 <= max(widths) <= 1.2


def reach_distances(scene: Scene) -> np.ndarray:
    """Per fruit: the shortest shoulder-to-fruit distance over base positions in the open.

    A base position is in the open when the folded robot's cylinder (radius 0.55 m, up to 1.5 m)
    clears every obstacle's bounding box; the shoulder may point any way, 0.15 m off centre.
    """
    f = scene.floor
    x, y = np.meshgrid(np.arange(f.xmin, f.xmax, 0.1), np.arange(f.ymin, f.ymax, 0.1))
    bases = np.stack([x.ravel(), y.ravel()], 1)
    free = np.ones(len(bases), dtype=bool)
    for _, lo, hi in boxes(scene):
        if lo[2] < 1.5:
            free &= np.linalg.norm(bases - np.clip(bases, lo[:2], hi[:2]), axis=1) >= 0.55
    bases = bases[free]
    out = []
    for fruit in scene.fruit:
        across = np.maximum(np.linalg.norm(bases - fruit.pos[:2], axis=1) - SHOULDER_OFFSET, 0)
        out.append(np.hypot(across, fruit.pos[2] - SHOULDER_HEIGHT).min())
    return np.array(out)


@pytest.mark.parametrize("name", PICKING)
def test_most_fruit_are_within_reach_and_some_are_not(scene_of, name: str) -> None:
    reach = np.concatenate([reach_distances(scene_of(name, seed)) for seed in SEEDS])
    reachable = reach <= REACH
    assert reachable.mean() >= 0.6
    assert not reachable.all()


@pytest.mark.parametrize("name", ["orchard", "trellis"])
@pytest.mark.parametrize("seed", SEEDS)
def test_some_fruit_are_hidden_behind_a_leaf(scene_of, name: str, seed: int) -> None:
    """Looking at a fruit from its aisle side (along +-y), a leaf is in the way for some."""
    scene = scene_of(name, seed)
    leaves = [p for p in scene.primitives if p.kind == "leaf"]
    rows = sorted({round(p.pos[1], 1) for p in scene.primitives if p.kind in ("trunk", "post")})
    hidden = 0
    for fruit in scene.fruit:
        row = min(rows, key=lambda r: abs(r - fruit.pos[1]))
        side = 1.0 if fruit.pos[1] >= row else -1.0
        ray = np.asarray(fruit.pos) + np.outer(np.linspace(0, 0.3, 61), [0, side, 0])
        hidden += any(np.any(signed_distance(ray, leaf) < 0) for leaf in leaves)
    assert 1 <= hidden < len(scene.fruit)


@pytest.mark.parametrize("seed", SEEDS)
def test_mountain_is_flat_at_start_and_goal_and_hilly_between(scene_of, seed: int) -> None:
    scene = scene_of("mountain", seed)
    t = scene.terrain
    heights = np.asarray(t.heights)
    assert scene.fruit == () and scene.primitives == ()
    assert (scene.floor.xmax - scene.floor.xmin) == pytest.approx(20.0)
    rows, cols = np.indices(heights.shape) * t.resolution
    for x, y in [(scene.base_start.x, scene.base_start.y), scene.goal[:2]]:
        assert np.all(heights[np.hypot(cols - x, rows - y) <= 2.0] == 0.0)
    assert heights.max() > 0.5 and heights.min() == 0.0


@pytest.mark.parametrize("seed", SEEDS)
def test_urban_has_buildings_but_open_start_and_goal(scene_of, seed: int) -> None:
    scene = scene_of("urban", seed)
    assert len(scene.primitives) >= 10
    assert all(p.kind == "building" and p.shape == "box" for p in scene.primitives)
    goal = np.asarray(scene.goal[:2])
    for _, lo, hi in boxes(scene):
        assert np.linalg.norm(goal - np.clip(goal, lo[:2], hi[:2])) >= KEEP_OUT_RADIUS
