"""The names of the visiting orders (`order.ORDERS`) and of the orders an episode takes
(`--order`): apart, so that the command line reads them without compiling the solvers."""

from __future__ import annotations

PLANNED_ORDERS = ("two-opt", "de", "exact")
"""The orders `order.ORDERS` solves as a visit plan (beside "nearest", its baseline)."""
DEFAULT_ORDER = "exact"
"""Measured best (scripts/bench_throughput.py, paired): orchard seeds 7100-7119 with an earlier
picksim, episode time -13.7% against nearest-first (worst seed -2.2%, shorter on 20 of
20), two-opt -11.7% and de -12.0% (each longer than nearest-first on 1 seed); seeds
10000:10050 with the motions at the robot's speed (dd5e921), -6.5% against nearest (longer on
17 of 50 seeds, the worst by 16.8%) and -6.8% against nearest-each; the same seeds at 9f23b96,
-6.3% against nearest (longer on 19, the worst by 20.8%) and -8.6% against nearest-each
(longer on 12, the worst by 28.2%)."""
NEAREST = "nearest"
"""In an episode, "nearest" is the classic greedy baseline with no plan: each time, the fruit
nearest to the base in the plane (`PickEpisode.next_fruit`), picked from where the base
stands when the arm reaches it from there (stances shared greedily)."""
NEAREST_EACH = "nearest-each"
"""Nearest-first with a stance of its own for every fruit: the base is driven to a stance
searched for each fruit (the one where it stands is tried only when that search finds none).
picksim before stance sharing (ccef6d5): the issue's baseline, beside which "nearest" is the
stronger one."""
UNPLANNED = (NEAREST, NEAREST_EACH)
"""The orders an episode follows with no visit plan."""
EPISODE_ORDERS = (*UNPLANNED, *PLANNED_ORDERS)
"""Every order an episode takes (`--order`)."""
