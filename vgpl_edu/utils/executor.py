"""Run independent trainings: here, in worker processes, or as Ray tasks on a cluster.

Every (method, seed) training of a table is independent of the others, so an experiment hands
the list of them to `run_jobs`, which returns their results in the order given:

- ``local``: `workers` processes on this machine (spawned, so each starts clean; one torch
  thread each), or this process itself when `workers` is 1;
- ``ray``: one Ray task per job, on the cluster at ``RAY_ADDRESS`` (started with ``ray start
  --head`` on one machine and ``ray start --address=...`` on the others), or on a Ray instance
  started here with `workers` CPUs when that variable is unset. Ray is an optional extra:
  ``pip install -e ".[ray]"``.

A job is a module-level function and its arguments (both must pickle); a training seeds itself
from its config, so the same seeds give the same results with either executor.
"""
from __future__ import annotations

import multiprocessing
import os
import sys
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from ..budget import QUIET_ENV_VAR, progress

EXECUTORS = ("local", "ray")
WORKERS_ENV_VAR = "VGPL_WORKERS"


def default_workers() -> int:
    """`VGPL_WORKERS` if set, else one worker per core, at most 2 (each training uses one thread);
    a ValueError naming the variable for a value that is not a positive integer."""
    value = os.environ.get(WORKERS_ENV_VAR, "").strip()
    if value:
        try:
            workers = int(value)
        except ValueError:
            workers = 0
        if workers < 1:
            raise ValueError(f"{WORKERS_ENV_VAR} must be a positive integer (worker processes); got {value!r}")
        return workers
    return max(1, min(2, os.cpu_count() or 1))


def check_executor(executor: str, workers: int | None) -> None:
    if executor not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(map(repr, EXECUTORS))}; got {executor!r}")
    if workers is not None and (not isinstance(workers, int) or isinstance(workers, bool) or workers < 1):
        raise ValueError(f"workers must be a positive integer; got {workers!r}")
    if workers is None and executor == "local":
        default_workers()  # a bad VGPL_WORKERS is named now, before any work


def run_jobs(fn: Callable[..., Any], jobs: Sequence[tuple], executor: str = "local",
             workers: int | None = None, desc: str = "trainings") -> list[Any]:
    """fn(*args) for every args in `jobs`, on `executor`; the results in the order of `jobs`.
    A job's error is raised here: the jobs not yet started are dropped, the running ones finish."""
    check_executor(executor, workers)
    jobs = list(jobs)
    if not jobs:
        return []
    cache = sys.modules.get("vgpl_edu.utils.checkpoint")
    if cache is not None and not os.environ.get(QUIET_ENV_VAR):
        cache.report_stale()  # why these models train again, one line per trainer family
    if executor == "ray":
        return _run_ray(fn, jobs, workers, desc)
    workers = min(default_workers() if workers is None else workers, len(jobs))
    if workers == 1:
        return [fn(*args) for args in jobs]
    print(f"running {len(jobs)} {desc}, {workers} at a time in worker processes", flush=True)
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"),
                               initializer=_start_worker, initargs=(os.getpid(),))
    try:
        futures = {pool.submit(fn, *args): i for i, args in enumerate(jobs)}
        results: list[Any] = [None] * len(jobs)
        for f in progress(as_completed(futures), total=len(jobs), desc=desc):  # one bar here, none in the workers
            results[futures[f]] = f.result()
    except BaseException:
        pool.shutdown(cancel_futures=True)  # the queued jobs do not start; the running ones finish
        raise
    pool.shutdown()
    return results


def _start_worker(parent: int) -> None:
    """A worker's initializer: no progress bars of its own (`VGPL_QUIET`; the caller shows one over
    the jobs), and it ends once its parent is gone (`_watch_parent`)."""
    os.environ[QUIET_ENV_VAR] = "1"
    _watch_parent(parent)


def _watch_parent(parent: int, every: float = 1.0) -> None:
    """A daemon thread that ends this worker once the process that started it is gone (killed,
    say, by Ctrl-C twice or `kill -9`), instead of leaving it training alone."""
    def watch() -> None:
        while True:
            if os.getppid() != parent:
                os._exit(1)
            time.sleep(every)

    threading.Thread(target=watch, name="watch-parent", daemon=True).start()


def _run_ray(fn: Callable[..., Any], jobs: list[tuple], workers: int | None, desc: str) -> list[Any]:
    try:
        import ray
    except ImportError:
        raise ImportError('executor "ray" needs Ray, an optional extra: pip install "vgpl_edu[ray]" '
                          '(in a checkout: pip install -e ".[ray]")') from None
    address = os.environ.get("RAY_ADDRESS") or None
    started = False
    if not ray.is_initialized():
        if address:  # an existing cluster: its machines bring their own CPUs
            try:
                ray.init(address=address, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as err:
                first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
                raise ValueError(f"RAY_ADDRESS={address!r}: no Ray cluster answers there ({first}); start one with "
                                 "`ray start --head`, or unset RAY_ADDRESS to run on a local Ray instance") from None
        else:
            ray.init(num_cpus=workers or default_workers(), include_dashboard=False, log_to_driver=False)
        started = True
    try:
        where = address or "a local Ray instance"
        print(f"running {len(jobs)} {desc} as Ray tasks on {where}", flush=True)
        remote = ray.remote(num_cpus=1)(fn)
        return ray.get([remote.remote(*args) for args in jobs])
    finally:
        if started:
            ray.shutdown()
