"""Run independent jobs in this process, a process pool or on Ray, yielding results as they
finish (``pilot evaluate`` and ``pilot collect`` share it)."""

from __future__ import annotations

from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any

from pilot.validation import check_choice

EXECUTORS = ("process", "ray")


def _init_worker() -> None:
    import os

    import numba

    numba.set_num_threads(1)  # one process per core already
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # read by torch when a planner imports it


def map_unordered(fn: Callable[..., Any], jobs: Sequence[tuple], workers: int = 1,
                  executor: str = "process", ray_address: str | None = None) -> Iterator[Any]:
    """Yield ``fn(*job)`` for every job, in the order they finish.

    ``executor="process"`` with ``workers == 1`` runs in this process; with more, a spawn
    pool of ``workers`` processes. ``"ray"`` submits every job to Ray (a local instance, or
    the cluster at ``ray_address``), which schedules them on its own cores. Close the
    iterator (``contextlib.closing``) to cancel what has not started.
    """
    check_choice(executor, EXECUTORS, "executor")
    if executor == "ray":
        import ray

        if not ray.is_initialized():
            ray.init(address=ray_address, include_dashboard=False, log_to_driver=False)
        remote = ray.remote(fn)
        pending = [remote.remote(*job) for job in jobs]
        try:
            while pending:
                finished, pending = ray.wait(pending, num_returns=1)
                yield ray.get(finished[0])
        finally:
            for ref in pending:
                ray.cancel(ref)
        return
    if workers == 1:
        for job in jobs:
            yield fn(*job)
        return
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn"),
                             initializer=_init_worker) as pool:
        pending = {pool.submit(fn, *job) for job in jobs}
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in finished:
                    yield future.result()
        finally:
            for future in pending:
                future.cancel()
