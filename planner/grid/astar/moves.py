"""Move tables for the compiled engine: flat offsets, step costs and the cells a move may not cut.

The engine works on a padded copy of the grid, flattened in C order as (a, b, c) with strides
(s0, s1, 1); a 2D grid is the slab a = 0. A border of blocked cells around the grid means a move
never needs a bounds check. "No corner cutting" (the Moving AI convention, extended to 3D): a
diagonal move is legal only if every cell of the unit box it crosses is free, i.e. every move
obtained by zeroing some of its non-zero components lands on a free cell. In 2D that is the two
side cells of a diagonal; in 3D up to six cells for a (1, 1, 1) move.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

CONNECTIVITIES: dict[int, tuple[int, ...]] = {2: (4, 8), 3: (6, 26)}
"""Grid dimension -> the connectivities the engine offers (first: axis moves only)."""


class MoveTable(NamedTuple):
    """Moves as parallel arrays; `sides[m, :nsides[m]]` must be free for move m."""

    deltas: np.ndarray  # (M, 3) int64 steps in (a, b, c)
    offsets: np.ndarray  # (M,) int64 flat offsets
    costs: np.ndarray  # (M,) float64 Euclidean step lengths
    sides: np.ndarray  # (M, 6) int64 flat offsets of the cells the move crosses
    nsides: np.ndarray  # (M,) int64


def move_deltas(ndim: int, connectivity: int) -> np.ndarray:
    """All unit steps of a grid, as (M, 3) (a, b, c) deltas; 2D grids never move along a."""
    if connectivity not in CONNECTIVITIES[ndim]:
        raise ValueError(f"{ndim}D grids are {CONNECTIVITIES[ndim]}-connected, not {connectivity}")
    axes = [(0,), (-1, 0, 1), (-1, 0, 1)] if ndim == 2 else [(-1, 0, 1)] * 3
    steps = [d for d in itertools.product(*axes) if any(d)]
    if connectivity in (4, 6):
        steps = [d for d in steps if sum(map(abs, d)) == 1]
    return np.array(steps, dtype=np.int64)


def move_table(ndim: int, connectivity: int, strides: tuple[int, int]) -> MoveTable:
    """The move table for a padded grid with strides (s0, s1, 1)."""
    deltas = move_deltas(ndim, connectivity)
    stride = np.array([strides[0], strides[1], 1], dtype=np.int64)
    sides = np.zeros((len(deltas), 6), dtype=np.int64)
    nsides = np.zeros(len(deltas), dtype=np.int64)
    for m, d in enumerate(deltas):
        nonzero = np.flatnonzero(d)
        k = 0
        for r in range(1, len(nonzero)):
            for keep in itertools.combinations(nonzero, r):
                part = np.zeros(3, dtype=np.int64)
                part[list(keep)] = d[list(keep)]
                sides[m, k] = part @ stride
                k += 1
        nsides[m] = k
    costs = np.sqrt((deltas**2).sum(axis=1)).astype(np.float64)
    return MoveTable(deltas, deltas @ stride, costs, sides, nsides)
