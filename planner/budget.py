"""Work budgets and search statuses, shared by every search (grid, lattice, sampling).

A budget counts work (expansions, iterations); seconds are only a safety net, so an outcome
never depends on how busy the machine is.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Status(enum.Enum):
    """How a search ended."""

    SOLVED = "solved"
    NO_PATH = "no_path"
    BUDGET_EXHAUSTED = "budget_exhausted"
    BAD_INPUT = "bad_input"


@dataclass(frozen=True)
class Budget:
    """Stop a search after this many expansions and/or seconds (None: no limit)."""

    max_expansions: int | None = None
    max_seconds: float | None = None
