"""Grid A*: every optimal variant against scipy's Dijkstra on random grids, bounds, paths, statuses.

The reference graph is built here independently of `grid.astar.moves`: a move between two free
cells exists when every cell of the unit box it crosses is free (no corner cutting).
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from picksim.planner.budget import Budget, Status
from picksim.planner.grid.astar import VARIANTS, GridSearcher, get_variant, heap, heuristics, plan


def _window(d, shape, towards: bool, part=None):
    """Slices selecting cells c (towards=False) or c + d (True) for every c with c + d inside;
    with `part`, the cells c + part instead."""
    part = d if part is None else part
    return tuple(
        slice(max(0, -x) + (y if towards else 0), n - max(0, x) + (y if towards else 0))
        for x, y, n in zip(d, part, shape, strict=True)
    )


def reference_graph(blocked: np.ndarray, connectivity: int, unit: bool = False) -> sp.csr_matrix:
    """The grid as a sparse graph: Euclidean step lengths, no cut corners (`unit`: pyastar2d's
    grid, every step costs 1 and only the landing cell must be free)."""
    shape, nd = blocked.shape, blocked.ndim
    index = np.arange(blocked.size).reshape(shape)
    rows, cols, weights = [], [], []
    for d in itertools.product((-1, 0, 1), repeat=nd):
        k = sum(map(abs, d))
        if k == 0 or (connectivity in (4, 6) and k > 1):
            continue
        ok = ~blocked[_window(d, shape, False)]
        parts = [d] if unit else itertools.product(*[(0, x) if x else (0,) for x in d])
        for part in parts:
            ok &= ~blocked[_window(d, shape, True, part)]  # the landing cell and every side cell
        rows.append(index[_window(d, shape, False)][ok])
        cols.append(index[_window(d, shape, True)][ok])
        weights.append(np.full(ok.sum(), 1.0 if unit else np.sqrt(k)))
    r, c, w = (np.concatenate(a) for a in (rows, cols, weights))
    return sp.csr_matrix((w, (r, c)), shape=(blocked.size, blocked.size))


def assert_valid_path(blocked: np.ndarray, connectivity: int, result, start, goal) -> None:
    """Connected, inside, free, no cut corner, axis moves only when 4/6-connected; cost matches."""
    path = result.path
    assert tuple(path[0]) == tuple(start) and tuple(path[-1]) == tuple(goal)
    assert np.all((path >= 0) & (path < blocked.shape))
    assert not blocked[tuple(path.T)].any()
    steps = np.diff(path, axis=0)
    assert np.all(np.abs(steps).max(axis=1) == 1)
    if connectivity in (4, 6):
        assert np.all(np.abs(steps).sum(axis=1) == 1)
    for cell, step in zip(path[:-1], steps, strict=True):
        for part in itertools.product(*[(0, s) if s else (0,) for s in step]):
            assert not blocked[tuple(cell + np.array(part))], f"cuts a corner at {cell}+{part}"
    assert result.cost == pytest.approx(np.sqrt((steps**2).sum(axis=1)).sum(), abs=1e-9)


def random_case(rng: np.random.Generator, shape: tuple[int, ...]):
    blocked = rng.random(shape) < rng.uniform(0.05, 0.4)
    free = np.flatnonzero(~blocked.ravel())
    if len(free) < 2:
        blocked.flat[:2] = False
        free = np.flatnonzero(~blocked.ravel())
    s, t = rng.choice(free, 2, replace=False)
    return blocked, s, t


def check_against_dijkstra(blocked, s, t, connectivity, variants) -> None:
    best = dijkstra(reference_graph(blocked, connectivity), indices=s)[t]
    start, goal = np.unravel_index(s, blocked.shape), np.unravel_index(t, blocked.shape)
    searcher = GridSearcher(blocked, connectivity)
    for name in variants:
        r = searcher.search(start, goal, name)
        if np.isinf(best):
            assert r.status is Status.NO_PATH, (name, r.reason)
            continue
        assert r.status is Status.SOLVED, (name, r.reason)
        assert_valid_path(blocked, connectivity, r, start, goal)
        if VARIANTS[name].optimal:
            assert r.cost == pytest.approx(best, abs=1e-6), name
        else:
            assert best - 1e-9 <= r.cost <= VARIANTS[name].bound(best) + 1e-9, name


@pytest.mark.parametrize("connectivity, maps", [(8, 200), (4, 60)])
def test_2d_variants_against_dijkstra(connectivity: int, maps: int) -> None:
    rng = np.random.default_rng(connectivity)
    variants = [n for n in VARIANTS if connectivity == 8 or not VARIANTS[n].pruned]
    for _ in range(maps):
        shape = (int(rng.integers(20, 41)), int(rng.integers(20, 41)))
        check_against_dijkstra(*random_case(rng, shape), connectivity, variants)


@pytest.mark.parametrize("connectivity, grids", [(26, 30), (6, 10)])
def test_3d_variants_against_dijkstra(connectivity: int, grids: int) -> None:
    rng = np.random.default_rng(connectivity)
    variants = [n for n in VARIANTS if connectivity == 26 or not VARIANTS[n].pruned]
    for _ in range(grids):
        shape = tuple(int(x) for x in rng.integers(8, 13, size=3))
        check_against_dijkstra(*random_case(rng, shape), connectivity, variants)


def test_unit_diagonals_is_pyastar2d_grid() -> None:
    rng = np.random.default_rng(11)
    for _ in range(40):
        blocked, s, t = random_case(rng, (30, 30))
        best = dijkstra(reference_graph(blocked, 8, unit=True), indices=s)[t]
        start, goal = np.unravel_index(s, blocked.shape), np.unravel_index(t, blocked.shape)
        searcher = GridSearcher(blocked, 8, unit_diagonals=True)
        for name in ("octile", "weighted"):
            r = searcher.search(start, goal, name)
            if np.isinf(best):
                assert r.status is Status.NO_PATH
            else:
                assert best <= r.cost <= VARIANTS[name].bound(best) + 1e-9
                assert name != "octile" or r.cost == best
        for name in ("classic", "angle-cosine", "pruned"):
            assert searcher.search(start, goal, name).status is Status.BAD_INPUT
    with pytest.raises(ValueError, match="2D, 8-connected"):
        GridSearcher(np.zeros((3, 3), bool), 4, unit_diagonals=True)


def test_reused_searcher_matches_fresh_ones() -> None:
    rng = np.random.default_rng(7)
    blocked = rng.random((30, 30)) < 0.25
    free = np.argwhere(~blocked)
    queries = [(tuple(free[i]), tuple(free[j])) for i, j in rng.integers(0, len(free), (20, 2))]
    reused = GridSearcher(blocked)
    for (start, goal), name in itertools.product(queries, VARIANTS):
        a, b = reused.search(start, goal, name), plan(blocked, start, goal, name)
        assert (a.status, a.cost, a.expanded, a.generated) == (b.status, b.cost, b.expanded,
                                                               b.generated)  # fmt: skip
        assert np.array_equal(a.path, b.path)


@pytest.mark.parametrize(
    "blocked, start, goal, status, words",
    [
        (np.zeros((5, 5), bool), (0, 0), (5, 0), Status.BAD_INPUT, "goal (5, 0) is outside"),
        (np.zeros((5, 5), bool), (-1, 0), (4, 4), Status.BAD_INPUT, "start (-1, 0) is outside"),
        (np.eye(5, dtype=bool), (0, 0), (4, 3), Status.BAD_INPUT, "start (0, 0) is blocked"),
        (np.eye(5, dtype=bool), (0, 1), (4, 4), Status.BAD_INPUT, "goal (4, 4) is blocked"),
        (np.ones((4, 4), bool), (0, 0), (3, 3), Status.BAD_INPUT, "start (0, 0) is blocked"),
        (np.zeros((5, 5), bool), (0, 0, 0), (4, 4), Status.BAD_INPUT, "has 3 coordinates"),
        (np.ones((1, 1), bool), (0, 0), (0, 0), Status.BAD_INPUT, "is blocked"),
        (np.eye(6, dtype=bool)[::-1], (0, 0), (5, 5), Status.NO_PATH, "not reachable"),
    ],
)
def test_statuses(blocked, start, goal, status: Status, words: str) -> None:
    for name in VARIANTS:
        r = plan(blocked, start, goal, name)
        assert r.status is status and words in r.reason, (name, r)
        assert len(r.path) == 0 and r.cost == float("inf")


def test_one_cell_grid_and_start_equal_goal() -> None:
    for name in VARIANTS:
        r = plan(np.zeros((1, 1), bool), (0, 0), (0, 0), name, budget=Budget(max_expansions=0))
        assert r.status is Status.SOLVED and r.cost == 0.0 and r.expanded == 0
        assert r.path.tolist() == [[0, 0]]
    r = plan(np.zeros((1, 1, 1), bool), (0, 0, 0), (0, 0, 0))
    assert r.solved and r.path.tolist() == [[0, 0, 0]]


def test_budgets() -> None:
    open_grid = np.zeros((200, 200), bool)
    r = plan(open_grid, (0, 0), (199, 150), "classic", budget=Budget(max_expansions=10))
    assert r.status is Status.BUDGET_EXHAUSTED and r.expanded == 10 and "budget" in r.reason
    r = plan(open_grid, (0, 0), (199, 150), "classic", budget=Budget(max_seconds=1e-9))
    assert r.status is Status.BUDGET_EXHAUSTED and 0 < r.expanded <= 4096
    r = plan(open_grid, (0, 0), (199, 150), "classic", budget=Budget(max_seconds=60))
    assert r.solved
    for bad in (Budget(max_expansions=-1), Budget(max_seconds=0.0)):
        r = plan(open_grid, (0, 0), (1, 1), budget=bad)
        assert r.status is Status.BAD_INPUT and "must be" in r.reason


def test_pruned_needs_full_connectivity() -> None:
    for blocked, conn in ((np.zeros((4, 4), bool), 4), (np.zeros((4, 4, 4), bool), 6)):
        r = plan(blocked, (0,) * blocked.ndim, (3,) * blocked.ndim, "pruned", connectivity=conn)
        assert r.status is Status.BAD_INPUT and "pruned needs" in r.reason


def test_heap_grows_past_its_first_capacity() -> None:
    blocked = np.zeros((80, 80), bool)
    blocked[70:, 70] = blocked[70, 70:] = True  # the goal's corner is walled off
    searcher = GridSearcher(blocked)
    capacity = searcher._heap.size // 2
    r = searcher.search((0, 0), (79, 79), "classic")
    assert r.status is Status.NO_PATH and r.generated > capacity


def test_tie_breaking_prefers_larger_g() -> None:
    """4-connected open grid: every monotone path is optimal and has the same f; preferring the
    deeper node walks one of them, expanding only the cells before the goal."""
    r = plan(np.zeros((11, 11), bool), (0, 0), (10, 10), "octile", connectivity=4)
    assert r.cost == 20 and r.expanded == 20


def test_pruning_saves_work_in_open_space() -> None:
    pair = ("octile", "pruned")
    r2 = [plan(np.zeros((64, 64), bool), (3, 5), (60, 41), v) for v in pair]
    assert r2[1].expanded < r2[0].expanded / 5 and r2[0].cost == pytest.approx(r2[1].cost)
    r3 = [plan(np.zeros((12, 12, 12), bool), (0, 1, 2), (11, 7, 9), v) for v in pair]
    assert r3[1].generated < r3[0].generated and r3[0].cost == pytest.approx(r3[1].cost)


def test_angle_cosine_term_is_the_documented_formula() -> None:
    omega = 5.0
    start, goal, node = np.array([0.0, 2, 3]), np.array([0.0, 9, 4]), np.array([0, 6, 8])
    hp = np.array([*goal, omega, *(goal - start), np.linalg.norm(goal - start)])
    vs, vn = goal - start, goal - node
    cos = vs @ vn / (np.linalg.norm(vs) * np.linalg.norm(vn))
    expected = np.linalg.norm(vn) + omega * (1 - cos)
    assert heuristics.heuristic_abc(0, 6, 8, heuristics.H_EUCLID, hp) == pytest.approx(expected)
    assert heuristics.heuristic_abc(0, 9, 4, heuristics.H_EUCLID, hp) == 0.0  # at the goal


def test_variant_specs() -> None:
    assert get_variant("weighted:w2=2").w2 == 2.0
    assert get_variant("angle-cosine:omega=12").label == "angle-cosine:omega=12"
    assert get_variant("classic").label == "classic"
    for bad, words in [
        ("astar", "unknown variant"),
        ("weighted:w3=1", "no parameter"),
        ("weighted:w2=x", "needs a number"),
        ("weighted:w2=0.5", "w2 >= w1"),
        ("pruned:w2=2", "takes no parameters"),
    ]:
        with pytest.raises(ValueError, match=words):
            get_variant(bad)


def test_bad_grids_raise() -> None:
    for bad in (np.zeros((3,), bool), np.zeros((0, 4), bool), np.zeros((2, 2, 2, 2), bool)):
        with pytest.raises(ValueError, match="non-empty 2D or 3D"):
            GridSearcher(bad)
    with pytest.raises(ValueError, match="connected"):
        GridSearcher(np.zeros((3, 3), bool), connectivity=6)


@pytest.mark.parametrize("connectivity, unit", [(4, False), (8, True)])
def test_one_word_heap_matches_two_word_heap(monkeypatch, connectivity: int, unit: bool) -> None:
    """Integer f, g and h (4-connected, unit diagonals) run on the one-word heap: the same order,
    so the same expansions, counts and paths as the two-word heap every other search uses."""
    rng = np.random.default_rng(5)
    grids = [
        rng.random((int(rng.integers(20, 60)), 50)) < rng.uniform(0.05, 0.4) for _ in range(12)
    ]
    cases = []
    for blocked in grids:
        free = np.argwhere(~blocked)
        picks = rng.integers(0, len(free), (6, 2))
        cases.append((blocked, [(tuple(free[i]), tuple(free[j])) for i, j in picks]))
    variants = ["octile", "weighted"] if unit else ["octile", "classic", "weighted"]

    def run_all():
        out = []
        for blocked, queries in cases:
            searcher = GridSearcher(blocked, connectivity, unit_diagonals=unit)
            for (start, goal), name in itertools.product(queries, variants):
                r = searcher.search(start, goal, name)
                out.append((r.status, r.cost, r.expanded, r.generated, r.path.tolist()))
        return out

    one_word = GridSearcher(grids[0], connectivity, unit_diagonals=unit)
    assert one_word._plan(get_variant("octile"))[4] > 0  # the one-word heap is in use
    first = run_all()
    monkeypatch.setattr(heap, "int_key_bits", lambda cells, h_max: None)
    patched = GridSearcher(grids[0], connectivity, unit_diagonals=unit)
    assert patched._plan(get_variant("octile"))[4] == 0  # now the two-word heap
    assert run_all() == first


def test_int_key_bits() -> None:
    assert heap.int_key_bits(1026**2, 2046) == (11, 21)  # a 1024^2 grid, 4-connected
    assert heap.int_key_bits(4098**2, 8190) is not None
    assert heap.int_key_bits(2**31 - 1, 2**16) is None  # f, h and cell need more than 63 bits


@pytest.mark.parametrize("connectivity", [4, 8])
def test_same_graph_as_pyastar2d(connectivity: int) -> None:
    """pyastar2d's 8-connected grid is the `unit_diagonals` one: same optimal costs."""
    pyastar2d = pytest.importorskip("pyastar2d")
    rng = np.random.default_rng(3)
    for _ in range(20):
        blocked, s, t = random_case(rng, (40, 40))
        start, goal = np.unravel_index(s, blocked.shape), np.unravel_index(t, blocked.shape)
        weights = np.where(blocked, np.inf, 1.0).astype(np.float32)
        path = pyastar2d.astar_path(weights, start, goal, connectivity == 8)
        r = GridSearcher(blocked, connectivity, unit_diagonals=connectivity == 8).search(
            start, goal, "octile"
        )
        if path is None:
            assert r.status is Status.NO_PATH
        else:
            assert r.cost == len(path) - 1


@pytest.mark.parametrize("strides", [(52 * 52, 52), (90 * 86, 86), (19 * 7, 7), (9 * 5, 5)])
def test_3d_prune_table_reused_across_shapes_equals_a_fresh_build(strides):
    """The pruning table is built once at reference strides and re-expressed per grid."""
    from picksim.planner.grid.astar import prune3d
    from picksim.planner.grid.astar.moves import move_table

    table = move_table(3, 26, strides)
    assert np.array_equal(prune3d.prune_table(table), prune3d._build(table))
