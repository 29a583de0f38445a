"""Moving AI Lab benchmark files: `.map` grids and `.scen` query lists.

Format (https://movingai.com/benchmarks/formats.html): a map is "type", "height H", "width W",
"map", then H rows of W characters. Terrain: `.` and `G` are ground and `S` swamp, all passable
land; `W` is water, passable between water cells but never entered from or left to land; `@`,
`O` (out of bounds), `T` (trees) and any other character are blocked. So a search that starts on
land never enters water, and one that starts in water stays in it: `read_map` gives the blocked
mask for land queries (every benchmark query starts on land); for a query that may start in
water, `read_terrain` gives the characters and `blocked_for(terrain, start)` the mask to search.
A scenario file is "version 1" then tab-separated rows: bucket, map, width, height, start x,
start y, goal x, goal y, optimal length. x is the column and y the row, (0, 0) top-left, so a
cell in array order is (y, x). Optimal lengths assume 8-connected moves, diagonal sqrt(2), no
corner cutting, and are printed to about 6 significant digits.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

PASSABLE = ".GS"  # land: moves between any two of these
WATER = "W"  # moves only between two water cells


class MovingAIFormatError(ValueError):
    """A .map or .scen file that does not follow the format; the message names file and line."""


@dataclass(frozen=True)
class Query:
    """One scenario row, with start and goal in array order (row, column)."""

    index: int
    bucket: int
    map_shape: tuple[int, int]  # (height, width) the query was made for
    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float


def read_map(path: str | Path) -> np.ndarray:
    """The map as a boolean (height, width) array, True = blocked for a search from land."""
    return blocked_for(read_terrain(path))


def blocked_for(terrain: np.ndarray, start: tuple[int, int] | None = None) -> np.ndarray:
    """True = blocked for a search from `start` (array order): everything but water if `start`
    is a water cell, else everything but land (also when `start` is None or off the map)."""
    inside = start is not None and len(start) == terrain.ndim
    inside = inside and all(0 <= x < n for x, n in zip(start, terrain.shape, strict=True))
    if inside and terrain[tuple(start)] == WATER:
        return terrain != WATER
    return ~np.isin(terrain, list(PASSABLE))


def read_terrain(path: str | Path) -> np.ndarray:
    """The map's characters as a (height, width) array of 1-character strings."""
    lines = _read(path).splitlines()
    header: dict[str, str] = {}
    for number, line in enumerate(lines, start=1):
        if line.strip() == "map":
            rows = lines[number : number + int(_need(header, "height", path))]
            break
        key, _, value = line.partition(" ")
        header[key] = value.strip()
    else:
        raise MovingAIFormatError(f"{path}: no 'map' line")
    height, width = int(_need(header, "height", path)), int(_need(header, "width", path))
    if len(rows) != height or any(len(r.rstrip("\r")) != width for r in rows):
        raise MovingAIFormatError(f"{path}: expected {height} rows of {width} characters")
    return np.array([list(r.rstrip("\r")) for r in rows], dtype="<U1").reshape(height, width)


def read_scen(path: str | Path) -> list[Query]:
    """The queries of a scenario file, in file order."""
    lines = _read(path).splitlines()
    if not lines or not lines[0].startswith("version"):
        raise MovingAIFormatError(f"{path}: line 1 should be 'version 1'")
    queries = []
    for number, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 9:
            raise MovingAIFormatError(f"{path}:{number}: expected 9 fields, got {len(fields)}")
        try:
            bucket, width, height, sx, sy, gx, gy = (int(fields[i]) for i in (0, 2, 3, 4, 5, 6, 7))
            optimal = float(fields[8])
        except ValueError:
            raise MovingAIFormatError(f"{path}:{number}: a field is not a number") from None
        queries.append(Query(len(queries), bucket, (height, width), (sy, sx), (gy, gx), optimal))
    return queries


def _read(path: str | Path) -> str:
    try:
        return Path(path).read_text()
    except OSError as exc:
        raise MovingAIFormatError(f"{path}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise MovingAIFormatError(f"{path}: not a text file") from None


def _need(header: dict[str, str], key: str, path: str | Path) -> str:
    value = header.get(key, "")
    if not value.isdigit():
        raise MovingAIFormatError(f"{path}: header needs '{key} <number>'")
    return value
