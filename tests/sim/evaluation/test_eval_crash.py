"""An evaluation survives a worker process that dies: the episode that killed it is recorded as
an error naming the cause, every other episode (beside it or queued) still runs and is
recorded as it came out."""

from picksim.sim.evaluation.episode_job import EpisodeSpec
from picksim.sim.evaluation.eval_backends import run_local
from tests.sim.evaluation.crash_job import job


def test_a_worker_crash_is_one_error_and_the_rest_goes_on():
    specs = [EpisodeSpec("orchard", seed, "de-astar") for seed in range(6)]
    results = []
    run_local(specs, 2, results.append, job)
    by_seed = {r["spec"]["seed"]: r for r in results}
    assert sorted(by_seed) == list(range(6)) and len(results) == 6
    assert by_seed[1]["status"] == "error" and "worker process died" in by_seed[1]["error"]
    assert all(by_seed[s]["status"] == "ok" for s in (0, 2, 3, 4, 5))
