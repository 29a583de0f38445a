"""Evaluation statistics against scipy: Wilson intervals, paired t intervals and Wilcoxon."""

import math

import numpy as np
import pytest
from scipy import stats

from picksim.sim.evaluation.eval_stats import paired, summarise, wilson


@pytest.mark.parametrize("k, n", [(0, 10), (3, 10), (10, 10), (47, 50), (1, 1), (500, 800)])
def test_wilson_matches_scipy(k, n):
    ref = stats.binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    assert wilson(k, n) == pytest.approx((ref.low, ref.high), abs=1e-12)


@pytest.mark.parametrize("n", range(1, 200))
def test_wilson_is_exact_at_the_ends(n):
    assert wilson(n, n)[1] == 1.0 and wilson(0, n)[0] == 0.0
    lo, hi = wilson(n // 2, n)
    assert lo <= (n // 2) / n <= hi


def test_wilson_of_no_trials_is_nan():
    assert all(math.isnan(x) for x in wilson(0, 0))


def _row(planner, seed, picked, reach, plan_s=1.0, status="ok"):
    return {
        "scene": "orchard",
        "planner": planner,
        "sway": 0.0,
        "seed": seed,
        "status": status,
        "fruits_total": 4,
        "fruits_reachable": reach,
        "fruits_picked": picked,
        "success_reachable": picked / reach if reach else None,
        "sim_time_s": 60.0,
        "cycle_time_s.with_base": 20.0 if picked else None,
        "cycle_time_s.arm_only": 10.0 if picked else None,
        "planning_time_s.arm": plan_s,
        "path_length_joint_rad": 3.0 * picked,
        "path_length_tcp_m": 1.0 * picked,
        "robot_obstacle_contacts": 0,
        "max_penetration_m": 0.0,
        "replans": 0,
    }


def test_summary_pools_fruit_and_skips_errored_episodes():
    rows = [_row("a", 0, 3, 4), _row("a", 1, 2, 2), _row("a", 2, 0, 0, status="error")]
    (g,) = summarise(rows)
    assert (g.episodes, g.errors, g.picked, g.reachable, g.fruits) == (3, 1, 5, 6, 8)
    assert g.success_reachable == pytest.approx(5 / 6)
    assert g.success_reachable_ci == pytest.approx(wilson(5, 6))
    assert g.picks_per_hour == pytest.approx(5 / 120 * 3600)
    assert g.joint_path_rad_per_pick == pytest.approx(3.0)


def test_paired_differences_match_scipy():
    rng = np.random.default_rng(0)
    rows = []
    plan_a, plan_b = rng.uniform(1, 2, 12), rng.uniform(1.5, 3, 12)
    for s in range(12):
        rows += [_row("a", s, 3, 4, plan_a[s]), _row("b", s, 2 + s % 3, 4, plan_b[s])]
    rows.append(_row("b", 99, 4, 4))  # unpaired: ignored
    diffs = {d.metric: d for d in paired(rows)}
    d = diffs["planning_s"]
    x = plan_a - plan_b
    assert d.n == 12 and d.mean_diff == pytest.approx(x.mean())
    half = stats.t.ppf(0.975, 11) * x.std(ddof=1) / np.sqrt(12)
    assert d.ci == pytest.approx((x.mean() - half, x.mean() + half))
    assert d.p_value == pytest.approx(stats.wilcoxon(x).pvalue)
    s = diffs["success_reachable"]
    assert (s.a_higher, s.equal, s.a_lower) == (4, 4, 4)
