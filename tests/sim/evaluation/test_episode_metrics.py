"""Metrics are strict JSON: a metric that is not finite is named, and an evaluation records
that episode as an error and goes on (trellis seed 12300 had `visit_plan.drive_s` = inf, and
`picksim eval` stopped with a traceback when its store could not write it)."""

import math

from picksim.sim.evaluation import episode_job, episode_metrics
from picksim.sim.evaluation.episode_metrics import non_finite


def test_non_finite_names_every_inf_and_nan_by_its_path():
    metrics = {"a": 1.0, "b": {"c": math.inf, "d": [0.5, math.nan, None]}, "e": "x", "f": 3,
               "g": True}  # fmt: skip
    assert non_finite(metrics) == ["b.c = inf", "b.d[1] = nan"]
    assert non_finite({"a": 1.0, "b": [2.0, {"c": 0.0}], "d": None}) == []


def test_an_episode_with_a_metric_not_finite_is_an_error_that_says_which(monkeypatch):
    real = episode_metrics._metrics

    def with_inf(*args):
        out = real(*args)
        out["visit_plan"] = {**out["visit_plan"], "drive_s": math.inf}
        return out

    monkeypatch.setattr(episode_metrics, "_metrics", with_inf)
    spec = episode_job.EpisodeSpec(scene="orchard", seed=1, planner="de-astar", fruits=1)
    result = episode_job.run_episode(spec)
    assert result["status"] == "error", result
    assert "metrics not finite: visit_plan.drive_s = inf" in result["error"]
