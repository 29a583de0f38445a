"""Moving AI files: reading them, terrain classes (swamp, water), and the 160 arena queries
solved at their optimal length."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

from picksim.planner.formats.movingai import (
    MovingAIFormatError,
    blocked_for,
    read_map,
    read_scen,
    read_terrain,
)
from picksim.planner.grid.astar import VARIANTS, GridSearcher
from tests.paths import ARENA
from tests.planner.grid.test_astar import assert_valid_path, reference_graph

needs_arena = pytest.mark.skipif(not ARENA.exists(), reason=f"{ARENA} not present")


@needs_arena
def test_arena_is_read() -> None:
    blocked = read_map(ARENA)
    queries = read_scen(f"{ARENA}.scen")
    assert blocked.shape == (49, 49) and blocked[0].all() and not blocked[3, 1]
    assert len(queries) == 160
    q = queries[2]  # "0 maps/dao/arena.map 49 49 1 13 4 12 3.41421"
    assert (q.start, q.goal, q.optimal, q.map_shape) == ((13, 1), (12, 4), 3.41421, (49, 49))


@needs_arena
@pytest.mark.parametrize("variant", [n for n, v in VARIANTS.items() if v.optimal])
def test_arena_queries_are_solved_at_optimal_length(variant: str) -> None:
    blocked = read_map(ARENA)
    queries = read_scen(f"{ARENA}.scen")
    graph = reference_graph(blocked, 8)
    sources = [np.ravel_multi_index(q.start, blocked.shape) for q in queries]
    best = dijkstra(graph, indices=sources)
    searcher = GridSearcher(blocked, 8)
    for q, row in zip(queries, best, strict=True):
        r = searcher.search(q.start, q.goal, variant)
        assert r.solved, (q, r.reason)
        assert r.cost == pytest.approx(row[np.ravel_multi_index(q.goal, blocked.shape)], abs=1e-6)
        assert r.cost == pytest.approx(q.optimal, rel=1e-5)  # the .scen prints ~6 digits
        assert_valid_path(blocked, 8, r, q.start, q.goal)


# a land query from the top-left to the right has to go round through the swamp row; straight
# across the water would be shorter, and the trees close the top
TERRAIN = """\
@@@@@@@@@
@..TTT..@
@..WWW..@
@.TWWWT.@
@.SSSSS.@
@OTTTTTG@
@@@@@@@@@
"""


def _terrain_map(tmp_path: Path) -> Path:
    path = tmp_path / "t.map"
    path.write_text(f"type octile\nheight 7\nwidth 9\nmap\n{TERRAIN}")
    return path


def _dijkstra(blocked: np.ndarray, start, goal) -> float:
    costs = dijkstra(
        reference_graph(blocked, 8), indices=np.ravel_multi_index(start, blocked.shape)
    )
    return float(costs[np.ravel_multi_index(goal, blocked.shape)])


def test_terrain_classes(tmp_path: Path) -> None:
    chars = np.array([list(r) for r in TERRAIN.splitlines()])
    terrain = read_terrain(_terrain_map(tmp_path))
    assert terrain.shape == (7, 9) and (terrain == chars).all()
    blocked = read_map(_terrain_map(tmp_path))
    assert not blocked[np.isin(chars, list(".GS"))].any()  # ground and swamp are land
    assert blocked[np.isin(chars, list("TW@O"))].all()  # water is not entered from land
    assert (blocked_for(terrain, (1, 1)) == blocked).all()
    assert (blocked_for(terrain, (2, 4)) == (chars != "W")).all()  # from water: water only


@pytest.mark.parametrize("variant", [n for n, v in VARIANTS.items() if v.optimal])
def test_land_query_goes_through_swamp_not_water(tmp_path: Path, variant: str) -> None:
    terrain = read_terrain(_terrain_map(tmp_path))
    start, goal = (1, 1), (5, 7)
    blocked = blocked_for(terrain, start)
    r = GridSearcher(blocked, 8).search(start, goal, variant)
    assert r.solved, r.reason
    assert_valid_path(blocked, 8, r, start, goal)
    cells = terrain[tuple(r.path.T)]
    assert "S" in cells and "W" not in cells
    assert r.cost == pytest.approx(_dijkstra(blocked, start, goal), abs=1e-9)
    assert r.cost == pytest.approx(10.0, abs=1e-9)  # 3 down, 6 across, 1 down
    assert _dijkstra(np.isin(terrain, list("@OT")), start, goal) < r.cost - 1  # water: shorter
    assert not GridSearcher(blocked, 8).search(start, (2, 4), variant).solved  # a water goal


@pytest.mark.parametrize("variant", [n for n, v in VARIANTS.items() if v.optimal])
def test_water_query_stays_in_water(tmp_path: Path, variant: str) -> None:
    terrain = read_terrain(_terrain_map(tmp_path))
    start, goal = (2, 3), (3, 5)
    blocked = blocked_for(terrain, start)
    r = GridSearcher(blocked, 8).search(start, goal, variant)
    assert r.solved, r.reason
    assert_valid_path(blocked, 8, r, start, goal)
    assert (terrain[tuple(r.path.T)] == "W").all()
    assert r.cost == pytest.approx(_dijkstra(blocked, start, goal), abs=1e-9)
    assert r.cost == pytest.approx(1 + np.sqrt(2), abs=1e-9)
    assert not GridSearcher(blocked, 8).search(start, (1, 1), variant).solved  # a land goal


def test_small_files_round_trip(tmp_path: Path) -> None:
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 3\nmap\n.@G\nT..\n")
    (tmp_path / "m.scen").write_text("version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t2.41421\n")
    assert read_map(tmp_path / "m.map").tolist() == [[False, True, False], [True, False, False]]
    (q,) = read_scen(tmp_path / "m.scen")
    assert (q.start, q.goal, q.map_shape) == ((0, 0), (1, 2), (2, 3))


@pytest.mark.parametrize(
    "name, text, words",
    [
        ("a.map", "type octile\nheight 2\nwidth 3\n..\n", "no 'map' line"),
        ("b.map", "type octile\nheight x\nwidth 3\nmap\n...\n", "height <number>"),
        ("c.map", "type octile\nheight 2\nwidth 3\nmap\n...\n..\n", "2 rows of 3"),
        ("d.scen", "0\tm.map\t3\t2\t0\t0\t2\t1\t2.4\n", "version 1"),
        ("e.scen", "version 1\n0\tm.map\t3\t2\t0\t0\n", "expected 9 fields"),
        ("f.scen", "version 1\n0\tm.map\t3\t2\t0\tz\t2\t1\t2.4\n", "not a number"),
    ],
)
def test_format_errors_name_file_and_problem(tmp_path: Path, name, text, words) -> None:
    path = tmp_path / name
    path.write_text(text)
    reader = read_map if name.endswith(".map") else read_scen
    with pytest.raises(MovingAIFormatError, match=words):
        reader(path)
    with pytest.raises(MovingAIFormatError, match="cannot read"):
        reader(tmp_path / "missing" / name)
