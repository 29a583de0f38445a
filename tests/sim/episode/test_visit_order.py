"""An episode follows its visit plan: fruit are tried in the plan's order, a fruit that shares
the stance before it is picked without a drive and without the arm going home in between,
and MuJoCo sees no robot contact (orchard seed 900, four fruit, not a tuning seed)."""

import pytest

from picksim.sim.episode import pick_episode
from picksim.sim.evaluation.episode_job import run_pick

SEED = 900


def test_the_plan_order_is_followed_and_shared_stances_skip_the_drive(monkeypatch):
    plans, events = [], []
    plan_visits = pick_episode.plan_visits
    monkeypatch.setattr(
        pick_episode,
        "plan_visits",
        lambda *a: plans.append(plan_visits(*a)) or plans[-1],
    )
    monkeypatch.setattr(
        pick_episode.PickEpisode, "_event", lambda self, text, level="INFO": events.append(text)
    )
    m = run_pick("orchard", SEED, "de-astar", 4, order="two-opt")
    assert m["order"] == "two-opt" and len(plans) == 1
    assert [f["name"] for f in m["fruit"]] == [f.name for f in plans[0].fruit]
    assert m["fruits_picked"] == 4 and m["robot_obstacle_contacts"] == 0
    assert len(plans[0].groups) < 4 and m["base_drives"] <= len(plans[0].groups)
    assert sum("not going home" in e for e in events) >= 1
    # the metrics report the plan the order was chosen on: its stances and estimated driving
    p = plans[0]
    assert m["visit_plan"] == {"stances": len(p.groups), "drive_s": p.drive_s,
                               "nearest_drive_s": p.nearest_drive_s}  # fmt: skip
    assert 0 < m["visit_plan"]["drive_s"] <= m["visit_plan"]["nearest_drive_s"] + 1e-9


def test_an_unknown_order_is_refused():
    from picksim.sim.errors import InputError
    from picksim.sim.evaluation.episode_job import check_episode_args

    with pytest.raises(InputError, match="unknown order 'random'"):
        check_episode_args("de-astar", None, 0.0, "random")
