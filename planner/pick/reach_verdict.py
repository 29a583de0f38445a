"""The reachability oracle's verdicts: the failure reasons it counts, the tally of one fruit's
search, and the answer it gives (the stance found, or why none was). Split out of
reach_oracle.py by job.

May import planner, robots and scenes; never mujoco or rerun.
"""

from __future__ import annotations

import re
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from picksim.scenes.model import Fruit

NO_IK = "no IK solution for the pre-grasp"
OFF_FLOOR = "base stance is off the floor"
IN_COLLISION = "pre-grasp configuration in collision"
FOLDED_IN_COLLISION = "the base cannot stand there with the arm folded"
LINE_IK = "approach line: IK failed on the line at #/#"
LINE_JUMP = "approach line: joint jump of # rad on the line"
LINE_IN_COLLISION = "approach line in collision"
"""The reasons (as `reason_class` gives them) of the stance search's tests that the oracle runs
on whole batches itself (tests/planner/test_reach_oracle.py holds them to check_candidate's)."""
LEVEL_NAMES = (
    "fast-search candidates",
    "axes, base behind",
    "axes, near base seeds",
    "axes, all base seeds",
    "axes, extra arm seeds",
)


@dataclass
class FruitReach:
    """The oracle's answer for one fruit (`why`: the stance found, or the failure counts)."""

    name: str
    reachable: bool
    why: dict = field(default_factory=dict)
    q: np.ndarray | None = None
    """The stance found (whole-body pre-grasp), exactly (`why` holds it rounded)."""
    axis: np.ndarray | None = None

    def as_dict(self) -> dict:
        return {"name": self.name, "reachable": self.reachable, "why": self.why}


def reason_class(reason: str) -> str:
    """A failure reason without its particulars (numbers, parenthesised details)."""
    text = re.sub(r"\([^)]*\)", "", reason)
    text = re.sub(r"\d+(\.\d+)?", "#", text)
    return " ".join(text.split()) or "unknown"


@dataclass
class SearchTally:
    """Counts of one fruit's search (what its verdict reports)."""

    reasons: Counter = field(default_factory=Counter)
    pruned: Counter = field(default_factory=Counter)
    seen: dict = field(default_factory=dict)
    drives: dict = field(default_factory=dict)
    footprints: dict = field(default_factory=dict)
    with_target: object = None
    """The static world with the target fruit hanging in it (driving, reaching the pre-grasp)."""
    line: object = None
    """The stance search's approach-line test (`StanceTests.line`: the robot's own boxes, the
    way back with the fruit held)."""
    candidates: int = 0
    ik_solves: int = 0
    skipped: int = 0
    refused: int = 0
    """Stances that passed every test and that `ReachOracle.reach`'s `accept` refused."""
    complete: bool = True


def _by_count(kv: tuple[str, int]) -> tuple[int, str]:
    return (-kv[1], kv[0])


def reachable(fruit: Fruit, found: tuple, st: SearchTally, home_arm_q: np.ndarray) -> FruitReach:
    """The answer for a fruit with a stance: `found` is (candidate, q) from the search."""
    (level, bearing, tilt, axis, *_), q = found
    return FruitReach(
        fruit.name,
        True,
        q=np.asarray(q, dtype=float).copy(),
        axis=np.asarray(axis, dtype=float).copy(),
        why={
            "stance": {
                "base": [round(float(v), 4) for v in q[:3]],
                "axis": [round(float(v), 4) for v in axis],
                "bearing_deg": round(float(np.degrees(bearing)) % 360.0, 2),
                "tilt_deg": round(float(np.degrees(tilt)), 2),
                "q": [round(float(v), 6) for v in q],
                "arm_motion_rad": round(float(np.linalg.norm(q[3:] - home_arm_q)), 4),
            },
            "level": LEVEL_NAMES[level],
            "axes_pruned": sum(st.pruned.values()),
            "candidates": st.candidates,
            "ik_solves": st.ik_solves,
            "seeds_skipped": st.skipped,
        },
    )


def unreachable(fruit: Fruit, st: SearchTally) -> FruitReach:
    """`reasons` counts candidates by why they failed; `axes_pruned` the approach axes
    ruled out before IK. The reason given is the commonest of the first, else of the
    second."""
    counts = dict(sorted(((k, v) for k, v in st.reasons.items() if v), key=_by_count))
    axes = dict(sorted(st.pruned.items(), key=_by_count))
    return FruitReach(
        fruit.name,
        False,
        {
            "reason": next(iter(counts), next(iter(axes), "no candidate")),
            "reasons": counts,
            "axes_pruned": axes,
            "candidates": st.candidates,
            "ik_solves": st.ik_solves,
            "seeds_skipped": st.skipped,
            "search": "complete" if st.complete else "budget exhausted",
        },
    )
