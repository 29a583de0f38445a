"""The typed outcome of one grid search: path, cost, search statistics and a status.

Counting conventions (the same for every variant, so ratios between variants mean something):
- `expanded`: nodes taken off OPEN whose successors were generated (popping the goal ends the
  search and is not an expansion; a start equal to the goal gives 0);
- `generated`: successor insertions into OPEN plus g-improvements of a node already on OPEN,
  the start included (for the jump-point variant a "successor" is a jump point);
- `cost`: the sum of step costs along `path` (1 per axis step, sqrt(2) and sqrt(3) diagonals).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from picksim.planner.budget import Budget, Status

__all__ = ["Budget", "GridResult", "Status"]


@dataclass(frozen=True)
class GridResult:
    """One search: `path` is an (n, ndim) int array of cells, start first, goal last."""

    status: Status
    path: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    cost: float = float("inf")
    expanded: int = 0
    generated: int = 0
    seconds: float = 0.0
    variant: str = ""
    reason: str = ""

    @property
    def solved(self) -> bool:
        return self.status is Status.SOLVED
