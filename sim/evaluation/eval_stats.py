"""Statistics of an evaluation's rows: grouped summaries with 95% intervals and paired tests.

- Success rates pool the fruit of a group's episodes (picked / reachable, picked / all) with a
  Wilson score interval. Fruit of one episode share a scene, so the interval is a little
  optimistic; the paired comparison below works per episode and does not have that problem.
- Paired comparison of two planners on the same (scene, sway, seed): per-episode differences of
  success over reachable, planning seconds and arm path length; mean difference with a t
  interval, how often a is higher / equal / lower, and the Wilcoxon signed-rank p-value
  (two-sided; 1.0 when every difference is zero).
"""

from __future__ import annotations

import itertools
import math
from collections import defaultdict
from dataclasses import dataclass

import numpy as np
from scipy import stats

Z95 = 1.959963984540054


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of k successes in n trials (nan, nan when n == 0)."""
    if n == 0:
        return (math.nan, math.nan)
    if not 0 <= k <= n:
        raise ValueError(f"wilson: need 0 <= k <= n, got k={k}, n={n}")
    p = k / n
    den = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / den
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    lo = 0.0 if k == 0 else max(0.0, mid - half)  # exact at the ends (rounding left 1 - 2e-16)
    hi = 1.0 if k == n else min(1.0, mid + half)
    return (lo, hi)


def planning_total(row: dict) -> float:
    return float(sum(v for k, v in row.items() if k.startswith("planning_time_s.") and v))


def _ok(rows: list[dict]) -> list[dict]:
    return [r for r in rows if r["status"] == "ok"]


@dataclass
class GroupSummary:
    scene: str
    planner: str
    sway: float
    episodes: int
    errors: int
    fruits: int
    reachable: int
    picked: int
    success_reachable: float
    success_reachable_ci: tuple[float, float]
    success_all: float
    success_all_ci: tuple[float, float]
    cycle_with_base_s: float
    cycle_arm_only_s: float
    picks_per_hour: float
    planning_s_per_episode: dict[str, float]
    joint_path_rad_per_pick: float
    tcp_path_m_per_pick: float
    contact_steps: int
    episodes_with_contacts: int
    max_penetration_m: float
    replans: int


def _weighted(rows: list[dict], key: str) -> float:
    w = [(r[key], r["fruits_picked"]) for r in rows if r.get(key) is not None]
    total = sum(n for _, n in w)
    return sum(v * n for v, n in w) / total if total else math.nan


def summarise(rows: list[dict]) -> list[GroupSummary]:
    """One summary per (scene, planner, sway), sorted."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["scene"], r["planner"], r["sway"])].append(r)
    out = []
    for (scene, planner, sway), members in sorted(groups.items()):
        ok = _ok(members)
        fruits = sum(r["fruits_total"] for r in ok)
        # fruit never attempted (the robot could not move) are not known to be unreachable
        reach = sum(r["fruits_reachable"] + r.get("fruits_not_attempted", 0) for r in ok)
        picked = sum(r["fruits_picked"] for r in ok)
        sim_s = sum(r["sim_time_s"] for r in ok)
        stages = sorted({k for r in ok for k in r if k.startswith("planning_time_s.")})
        out.append(
            GroupSummary(
                scene=scene,
                planner=planner,
                sway=sway,
                episodes=len(members),
                errors=len(members) - len(ok),
                fruits=fruits,
                reachable=reach,
                picked=picked,
                success_reachable=picked / reach if reach else math.nan,
                success_reachable_ci=wilson(picked, reach),
                success_all=picked / fruits if fruits else math.nan,
                success_all_ci=wilson(picked, fruits),
                cycle_with_base_s=_weighted(ok, "cycle_time_s.with_base"),
                cycle_arm_only_s=_weighted(ok, "cycle_time_s.arm_only"),
                picks_per_hour=picked / sim_s * 3600 if sim_s else math.nan,
                planning_s_per_episode={
                    k.split(".", 1)[1]: float(np.mean([r.get(k) or 0.0 for r in ok]))
                    for k in stages
                },
                joint_path_rad_per_pick=(
                    sum(r["path_length_joint_rad"] for r in ok) / picked if picked else math.nan
                ),
                tcp_path_m_per_pick=(
                    sum(r["path_length_tcp_m"] for r in ok) / picked if picked else math.nan
                ),
                contact_steps=sum(r["robot_obstacle_contacts"] for r in ok),
                episodes_with_contacts=sum(r["robot_obstacle_contacts"] > 0 for r in ok),
                max_penetration_m=max((r["max_penetration_m"] for r in ok), default=0.0),
                replans=sum(r["replans"] for r in ok),
            )
        )
    return out


@dataclass
class PairedDiff:
    """Planner a minus planner b over the episodes both ran (same scene, sway and seed)."""

    scene: str
    sway: float
    a: str
    b: str
    metric: str
    n: int
    mean_diff: float
    ci: tuple[float, float]
    a_higher: int
    equal: int
    a_lower: int
    p_value: float


PAIRED_METRICS = {
    "success_reachable": lambda r: r["success_reachable"],
    "planning_s": planning_total,
    "joint_path_rad": lambda r: r["path_length_joint_rad"],
}


def _paired(d: np.ndarray) -> tuple[float, tuple[float, float], float]:
    mean = float(d.mean())
    if np.all(d == 0):
        return mean, (mean, mean), 1.0
    if len(d) < 2:
        return mean, (mean, mean), math.nan
    half = float(stats.t.ppf(0.975, len(d) - 1) * d.std(ddof=1) / math.sqrt(len(d)))
    p = 1.0 if np.all(d == 0) else float(stats.wilcoxon(d, zero_method="zsplit").pvalue)
    return mean, (mean - half, mean + half), p


def paired(rows: list[dict]) -> list[PairedDiff]:
    """Every pair of planners within each (scene, sway), on the seeds both finished."""
    by = defaultdict(dict)
    for r in _ok(rows):
        by[(r["scene"], r["sway"])].setdefault(r["planner"], {})[r["seed"]] = r
    out = []
    for (scene, sway), planners in sorted(by.items()):
        for a, b in itertools.combinations(sorted(planners), 2):
            seeds = sorted(set(planners[a]) & set(planners[b]))
            for name, get in PAIRED_METRICS.items():
                pairs = [(get(planners[a][s]), get(planners[b][s])) for s in seeds]
                pairs = [(x, y) for x, y in pairs if x is not None and y is not None]
                if not pairs:
                    continue
                d = np.array([x - y for x, y in pairs], dtype=float)
                mean, ci, p = _paired(d)
                out.append(
                    PairedDiff(
                        scene=scene,
                        sway=sway,
                        a=a,
                        b=b,
                        metric=name,
                        n=len(d),
                        mean_diff=mean,
                        ci=ci,
                        a_higher=int((d > 0).sum()),
                        equal=int((d == 0).sum()),
                        a_lower=int((d < 0).sum()),
                        p_value=p,
                    )
                )
    return out
