"""Run `run_episode` over many specs: a local process pool or Ray tasks, one thread per worker.

Both backends call `on_result(result)` in the calling process as each episode finishes (in
completion order), so the caller can store it at once. Workers run with one thread for
BLAS/OpenMP/numba: the parallelism is across episodes, and oversubscribed threads would make
N workers slower than N cores allow.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence

from sim.episode_job import EpisodeSpec, run_episode

BACKENDS = ("local", "ray")
ONE_THREAD = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}

OnResult = Callable[[dict], None]


def _restore(saved: dict[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def run_local(specs: Sequence[EpisodeSpec], workers: int, on_result: OnResult) -> None:
    """A pool of `workers` spawned processes (spawn: no state inherited from this process).
    The one-thread variables are set while the pool runs, so the children start with them."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    if not specs:
        return
    saved = {k: os.environ.get(k) for k in ONE_THREAD}
    os.environ.update(ONE_THREAD)
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    try:
        pending = {pool.submit(run_episode, s) for s in specs}
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                on_result(fut.result())
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        _restore(saved)


def run_ray(
    specs: Sequence[EpisodeSpec], workers: int, address: str | None, on_result: OnResult
) -> None:
    """The same function as Ray tasks (one CPU each). `address` joins a running cluster
    ("auto" finds the local one); without it a local Ray with `workers` CPUs is started. A Ray
    already initialised by the caller is used as it is and left running."""
    import ray

    owned = not ray.is_initialized()
    saved = {k: os.environ.get(k) for k in ONE_THREAD}
    if owned:
        if address:  # a running cluster: its workers get the variables through the job's env
            ray.init(
                address=address, runtime_env={"env_vars": dict(ONE_THREAD)}, log_to_driver=False
            )
        else:  # a local Ray: raylet and workers inherit this process's environment
            os.environ.update(ONE_THREAD)
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(run_episode)
        pending = [task.remote(s) for s in specs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                on_result(ray.get(ref))
    finally:
        if owned:
            ray.shutdown()
        _restore(saved)


def run_specs(
    specs: Sequence[EpisodeSpec],
    backend: str,
    workers: int,
    on_result: OnResult,
    address: str | None = None,
) -> None:
    """Dispatch to the named backend."""
    if backend == "local":
        run_local(specs, workers, on_result)
    elif backend == "ray":
        run_ray(specs, workers, address, on_result)
    else:
        raise ValueError(f"unknown backend {backend!r}")
