"""Run independent jobs in this process, a process pool or on Ray, yielding results as they
finish (``pilot evaluate`` and ``pilot collect`` share it).

A Ray address that cannot be reached is one :class:`~pilot.errors.ConfigError` line, before
Ray prints anything: ``host:port`` (or ``ray://host:port``) is first tried with a plain TCP
connection (``RAY_CONNECT_TIMEOUT_S``), since Ray itself would log a screenful of retries
for a minute or more; what ``ray.init`` still refuses (``auto`` with no running cluster, a
version mismatch) is caught and reported as one line too.
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from multiprocessing import get_context
from typing import Any

from pilot.errors import ConfigError
from pilot.validation import check_choice

EXECUTORS = ("process", "ray")
#: how long the reachability check of a Ray address waits for a TCP connection (s)
RAY_CONNECT_TIMEOUT_S = 3.0
#: addresses Ray resolves itself (no host:port to try first)
RAY_SPECIAL_ADDRESSES = ("auto", "local")


def _host_port(address: str) -> tuple[str, int]:
    """``host:port`` (optionally ``ray://``-prefixed, IPv6 as ``[::1]:port``) parsed, or one
    ConfigError."""
    rest = address[len("ray://"):] if address.startswith("ray://") else address
    host, sep, port = rest.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535:
        raise ConfigError(f"--ray-address {address!r} is not host:port (e.g. 127.0.0.1:6379), "
                          f"ray://host:port, auto or local")
    return host, int(port)


def check_ray_address(address: str | None) -> None:
    """One ConfigError line unless ``address`` is None (a local instance), ``auto``,
    ``local`` or a ``host:port`` that accepts a TCP connection within
    ``RAY_CONNECT_TIMEOUT_S``."""
    if address is None or address in RAY_SPECIAL_ADDRESSES:
        return
    if not isinstance(address, str):
        raise ConfigError(f"--ray-address must be a string, got {address!r}")
    host, port = _host_port(address.strip())
    try:
        with socket.create_connection((host, port), timeout=RAY_CONNECT_TIMEOUT_S):
            pass
    except OSError as err:
        why = err.strerror or type(err).__name__.replace("Error", " error").lower()
        raise ConfigError(f"cannot reach a Ray cluster at {address} ({why}); start one "
                          f"(ray start --head) or leave out --ray-address for a local "
                          f"instance") from None


def _init_ray(ray: Any, address: str | None) -> None:
    """``ray.init`` on ``address``; its refusal as one line. Ray installs a SIGTERM handler
    of its own (``sys.exit``); the caller's is put back, so that ``pilot`` stops on SIGTERM
    as on Ctrl-C with Ray too."""
    import signal
    import threading

    main_thread = threading.current_thread() is threading.main_thread()
    sigterm = signal.getsignal(signal.SIGTERM) if main_thread else None
    try:
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as err:
        message = " ".join(str(err).split()) or type(err).__name__
        raise ConfigError(f"cannot start Ray on {address or 'this machine'}: "
                          f"{message}") from None
    finally:
        if sigterm is not None:
            signal.signal(signal.SIGTERM, sigterm)


def _init_worker() -> None:
    import os
    import signal

    import numba

    # the parent stops the pool (a Ctrl-C to the process group would otherwise print a
    # traceback from every idle worker); OSQP still catches one inside a solve, which then
    # fails that job only
    signal.signal(signal.SIGINT, signal.SIG_IGN)

    from pilot.threads import set_kernel_threads

    numba.set_num_threads(1)  # one process per core already
    set_kernel_threads(1)  # whatever the parent allowed
    os.environ.setdefault("OMP_NUM_THREADS", "1")  # read by torch when a planner imports it


def _new_pool(workers: int) -> ProcessPoolExecutor:
    return ProcessPoolExecutor(workers, mp_context=get_context("spawn"),
                               initializer=_init_worker)


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    """Stop a pool's worker processes now (``terminate_workers`` from Python 3.14 on)."""
    if hasattr(pool, "terminate_workers"):
        pool.terminate_workers()
        return
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        process.terminate()


def map_unordered(fn: Callable[..., Any], jobs: Sequence[tuple], workers: int = 1,
                  executor: str = "process", ray_address: str | None = None) -> Iterator[Any]:
    """Yield ``fn(*job)`` for every job, in the order they finish.

    ``executor="process"`` with ``workers == 1`` runs in this process; with more, a spawn
    pool of ``workers`` processes, submitted every job in order. ``"ray"`` submits
    every job to Ray (a local instance, or the cluster at ``ray_address``), which schedules
    them on its own cores. Close the iterator (``contextlib.closing``) to cancel what has
    not started; a pool's running jobs are then stopped too (its workers terminated), as on
    an interrupt or an error.
    """
    check_choice(executor, EXECUTORS, "executor")
    if executor == "ray":
        import ray

        check_ray_address(ray_address)  # even with Ray running: a bad address is not ignored
        if not ray.is_initialized():
            _init_ray(ray, ray_address)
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
    pool = _new_pool(workers)
    try:
        pending = {pool.submit(fn, *job) for job in jobs}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                yield future.result()
    except BaseException:  # an interrupt, an error, or the caller closing early
        # the pool marks what has not run as failed (cancelling first would race that)
        _terminate_workers(pool)  # running jobs are not waited for
        raise
    finally:
        pool.shutdown()
