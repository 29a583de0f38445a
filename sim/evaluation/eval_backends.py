"""Run `run_episode` over many specs: a local process pool or Ray tasks, one thread per worker.

Both backends call `on_result(result)` in the calling process as each episode finishes (in
completion order), so the caller can store it at once. Workers run with one thread for
BLAS/OpenMP/numba: the parallelism is across episodes, and oversubscribed threads would make
N workers slower than N cores allow.

Process hygiene of the local pool: a worker ends with its parent, even one killed with SIGKILL
(Linux: PR_SET_PDEATHSIG; everywhere: a thread that watches the parent pid), and never sees
SIGINT (Ctrl-C reaches the whole process group): the parent takes the KeyboardInterrupt, stops
the workers and leaves what was stored. `open_backend` joins Ray before the caller writes
anything, so a cluster that does not answer is an `InputError` and no output.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING

from picksim.sim.errors import InputError

if TYPE_CHECKING:
    from picksim.sim.evaluation.episode_job import EpisodeSpec
# `run_episode` is imported where it is used: a pool worker imports this module to run
# `_worker_init`, and should be tied to its parent before the seconds of MuJoCo/Pinocchio/numba
# imports that the first episode brings.

BACKENDS = ("local", "ray")
ONE_THREAD = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
    "NUMBA_NUM_THREADS": "1",
}
PARENT_POLL_S = 0.5
"""How often a pool worker checks that its parent is alive (the fallback to PR_SET_PDEATHSIG)."""
RAY_PROBE_S = 3.0
"""How long a TCP connection to `--address` may take before we say no cluster answers there."""
PR_SET_PDEATHSIG = 1  # <linux/prctl.h>

OnResult = Callable[[dict], None]


def _restore(saved: dict[str, str | None]) -> None:
    for k, v in saved.items():
        if v is None:
            os.environ.pop(k, None)
        else:
            os.environ[k] = v


def _worker_init(parent: int) -> None:
    """First thing in each pool worker: ignore SIGINT (the parent stops us), die with `parent`.

    The worker was started with SIGINT blocked (see `run_local`), so no Ctrl-C can reach it
    while it imports; from here on SIGINT is ignored as well."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if sys.platform.startswith("linux"):
        import ctypes

        try:  # SIGKILL when the parent's spawning thread (the main thread) is gone
            ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass  # no prctl: the watcher thread below still ends us
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)
    threading.Thread(target=_watch_parent, args=(parent,), name="parent-watch", daemon=True).start()


def _watch_parent(parent: int) -> None:
    """The portable fallback: an orphan is re-parented (to init or a subreaper), so its parent
    pid changes; end the worker then, without cleanup (the parent owns every output)."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_S)
    os._exit(1)


def _stop_workers(pool) -> None:
    """Terminate the pool's workers now instead of letting them finish the queued episodes."""
    processes = getattr(pool, "_processes", None) or {}  # CPython's pid -> Process map
    for p in list(processes.values()):
        with contextlib.suppress(Exception):
            p.terminate()


@contextlib.contextmanager
def _sigint_blocked() -> Iterator[None]:
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


ISOLATE_AFTER = 2
"""An episode left unfinished by this many broken pools runs alone next: if its worker dies
again, it is the one that kills it (the others were only beside it or queued)."""


def run_local(
    specs: Sequence[EpisodeSpec],
    workers: int,
    on_result: OnResult,
    job: Callable[[EpisodeSpec], dict] | None = None,
) -> None:
    """A pool of `workers` spawned processes (spawn: no state inherited from this process).
    The one-thread variables are set while the pool runs, so the children start with them.

    A worker that dies (a crash in native code, killed for memory) breaks the pool: the
    episodes it left unfinished run again in a new one; one left unfinished ISOLATE_AFTER
    times runs alone, and if its worker dies then too it is recorded as an error
    (`episode_job.crashed`) and the evaluation goes on. Ctrl-C (or an error in `on_result`)
    terminates the workers at once: the episodes they were running are lost, those already
    passed to `on_result` are not. `job` (default `run_episode`) is what a worker runs."""
    from picksim.sim.evaluation.episode_job import crashed, run_episode

    job = job or run_episode
    todo = list(range(len(specs)))
    broken = [0] * len(specs)
    while todo:
        alone = [i for i in todo if broken[i] >= ISOLATE_AFTER][:1]
        batch = alone or todo
        unfinished = _run_pool([specs[i] for i in batch], workers, on_result, job)
        left = {batch[k] for k in unfinished}
        if alone and left:
            on_result(crashed(specs[alone[0]]))
            left.clear()
        for i in left:
            broken[i] += 1
        todo = [i for i in todo if i in left or i not in batch]


def _run_pool(specs: Sequence[EpisodeSpec], workers: int, on_result: OnResult, job) -> list[int]:
    """Run `specs` in one pool; the indices of those a broken pool left unfinished."""
    import multiprocessing
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
    from concurrent.futures.process import BrokenProcessPool

    saved = {k: os.environ.get(k) for k in ONE_THREAD}
    os.environ.update(ONE_THREAD)
    ctx = multiprocessing.get_context("spawn")
    pool = ProcessPoolExecutor(
        max_workers=min(workers, len(specs)), mp_context=ctx, initializer=_worker_init,
        initargs=(os.getpid(),),
    )  # fmt: skip
    unfinished = []
    try:
        # The workers are spawned by these submits, in this thread. With SIGINT blocked here
        # they inherit the blocked mask, so a Ctrl-C while they import cannot interrupt them
        # (with a traceback each); a Ctrl-C meanwhile stays pending for us and is raised below.
        with _sigint_blocked():
            index = {pool.submit(job, s): k for k, s in enumerate(specs)}
        pending = set(index)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                try:
                    result = fut.result()
                except BrokenProcessPool:
                    unfinished.append(index[fut])
                    continue
                on_result(result)
    except BaseException:
        _stop_workers(pool)
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        _restore(saved)
    return sorted(unfinished)


def _host_port(address: str) -> tuple[str, int] | None:
    """`host:port` (optionally `ray://`, `[v6]:port`) -> (host, port); None for `auto` etc."""
    rest = address.split("://", 1)[-1]
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit():
        return None
    return host.strip("[]"), int(port)


def _probe(address: str) -> None:
    """Fail fast where nothing listens: Ray itself retries for minutes (or waits on a token
    check first, whose message does not say that there is no cluster)."""
    hp = _host_port(address)
    if hp is None:
        return
    try:
        socket.create_connection(hp, timeout=RAY_PROBE_S).close()
    except OSError as exc:
        why = exc.strerror or type(exc).__name__
        if isinstance(exc, TimeoutError):
            why = f"no answer in {RAY_PROBE_S:g} s"
        raise InputError(f"no Ray cluster answers at --address {address} ({why})") from exc


@contextlib.contextmanager
def ray_session(workers: int, address: str | None) -> Iterator[None]:
    """Ray, initialised for the duration: `address` joins a running cluster ("auto" finds the
    local one); without it a local Ray with `workers` CPUs is started. A Ray already
    initialised by the caller is used as it is and left running. Failing to join is an
    InputError (one line)."""
    import ray

    owned = not ray.is_initialized()
    saved = {k: os.environ.get(k) for k in ONE_THREAD}
    if owned:
        if address:  # a running cluster: its workers get the variables through the job's env
            _probe(address)
            try:
                ray.init(
                    address=address,
                    runtime_env={"env_vars": dict(ONE_THREAD)},
                    log_to_driver=False,
                )
            except (ConnectionError, RuntimeError, ValueError) as exc:
                first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
                raise InputError(f"cannot join Ray at --address {address}: {first}") from exc
        else:  # a local Ray: raylet and workers inherit this process's environment
            os.environ.update(ONE_THREAD)
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        yield
    finally:
        if owned:
            ray.shutdown()
        _restore(saved)


@contextlib.contextmanager
def open_backend(backend: str, workers: int, address: str | None = None) -> Iterator[None]:
    """Whatever the backend needs before any episode, set up before the caller writes output
    (Ray: joined or started here, shut down on exit); nothing for the local pool."""
    if backend == "ray":
        with ray_session(workers, address):
            yield
    else:
        yield


def run_ray(
    specs: Sequence[EpisodeSpec], workers: int, address: str | None, on_result: OnResult
) -> None:
    """The same function as Ray tasks (one CPU each), in a `ray_session(workers, address)`
    (none is started where the caller already initialised Ray, e.g. through `open_backend`)."""
    import ray

    from picksim.sim.evaluation.episode_job import run_episode

    with ray_session(workers, address):
        task = ray.remote(num_cpus=1, max_retries=0)(run_episode)
        pending = [task.remote(s) for s in specs]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                on_result(ray.get(ref))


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
