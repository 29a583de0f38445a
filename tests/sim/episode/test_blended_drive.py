"""Drives with the arm's fold and unfold (or, from a drop, its way straight to the pre-grasp)
blended in: what runs passes the whole-body check at a
finer step than the one that admitted it, MuJoCo sees no robot contact, the same fruit are
picked as with the motions one after another, in less simulated time; and a blend the check
refuses falls back to that sequence (orchard seed 904, four fruit: not a tuning seed; it has
both kinds of blend from a drop since the motions run at the limits: seed 901, used before,
now blends every drive from the drop pose)."""

import numpy as np
import pytest

from picksim.planner.arm.timing import Trajectory
from picksim.sim.episode import blended_drive, drive_stage, pick_episode
from picksim.sim.evaluation.episode_job import run_pick

SEED = 904


def _episode(monkeypatch, refuse: bool):
    events, rechecks = [], []
    real = blended_drive.blend

    def blend(motion, q, goal, *args):
        planned = real(motion, q, goal, *args)
        if planned is not None:
            whole = motion.planner.whole_body_checker(motion.others(), None)
            pos = planned.trajectory.positions
            fine = np.linspace(0.0, 1.0, 5)[:, None, None]  # 4x the check's sampling
            qs = (pos[:-1] + fine * (pos[1:] - pos[:-1])[None]).reshape(-1, pos.shape[1])
            rechecks.append(bool(whole.valid(qs).all()))
        return None if refuse else planned

    monkeypatch.setattr(drive_stage, "blend", blend)
    monkeypatch.setattr(
        pick_episode.PickEpisode, "_event", lambda self, text, level="INFO": events.append(text)
    )
    return run_pick("orchard", SEED, "de-astar", 4), events, rechecks


@pytest.fixture(scope="module")
def both():
    with pytest.MonkeyPatch.context() as mp:
        blended = _episode(mp, refuse=False)
    with pytest.MonkeyPatch.context() as mp:
        sequential = _episode(mp, refuse=True)
    return blended, sequential


def test_blended_drives_are_checked_free_and_save_time(both):
    (m, events, rechecks), (seq, seq_events, _) = both
    blends = [e for e in events if "blended in" in e]
    # from a drop: driving in the drop pose where that checks free, else folded home
    assert any("way from the drop to the pre-grasp" in e for e in blends), events
    assert any("fold, unfold" in e for e in blends), events
    assert rechecks and all(rechecks)  # every admitted blend is free at 4x the check's step
    assert m["robot_obstacle_contacts"] == 0 and m["contact_stops"] == 0
    assert m["fruits_picked"] == seq["fruits_picked"] == m["fruits_reachable"] == 4
    assert m["base_drives"] == seq["base_drives"] >= 2
    saved = seq["sim_time_s"] - m["sim_time_s"]
    assert saved > 0.5 * len(blends), (seq["sim_time_s"], m["sim_time_s"], len(blends))


def test_a_refused_blend_falls_back_to_the_motions_in_turn(both):
    _, (seq, events, _) = both
    assert not any("blended in" in e for e in events)
    assert seq["robot_obstacle_contacts"] == 0 and seq["fruits_picked"] == 4


def test_the_fold_starts_with_the_drive_and_the_unfold_ends_with_it():
    t = np.linspace(0.0, 1.0, 3)
    fold = Trajectory(t, np.array([[1.0], [0.5], [0.0]]), np.full((3, 1), -1.0), "toppra")
    unfold = Trajectory(t, np.array([[0.0], [1.0], [2.0]]), np.full((3, 1), 2.0), "toppra")
    at = np.array([0.0, 0.5, 1.5, 2.5, 3.0])
    q, qd = blended_drive._arm_at(fold, unfold, np.zeros(1), at, 2.0)
    np.testing.assert_allclose(q[:, 0], [1.0, 0.5, 0.0, 1.0, 2.0])
    np.testing.assert_allclose(qd[:, 0], [-1.0, -1.0, 0.0, 2.0, 2.0])


def test_a_later_unfold_overlaps_less_of_the_drive_and_never_the_fold():
    timeline = blended_drive.timeline
    assert timeline(3.0, 1.0, 1.0, 1.0) == (2.0, 3.0)  # all of it at the drive's end
    assert timeline(3.0, 1.0, 1.0, 0.3) == pytest.approx((2.7, 3.7))  # 0.3 s of it
    assert timeline(1.5, 1.0, 1.0, 1.0) == (1.0, 2.0)  # after the fold: the drive waits
    assert timeline(3.0, 1.2, None, 1.0) == (0.0, 3.0)  # a fold alone
    assert timeline(1.0, 1.2, None, 1.0) == (0.0, 1.2)
    overlaps = blended_drive.UNFOLD_OVERLAPS
    assert overlaps[0] == 1.0 and list(overlaps) == sorted(overlaps, reverse=True)
