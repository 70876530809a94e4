"""Run a Ray check in its own driver process, so that Ray cannot end the test session.

Ray's driver exits the process at once (exit 1, Python's buffers unflushed) when it loses
its local GCS or raylet, which a loaded 2-core machine can bring about; inside pytest that
ends the whole tier with no report. Here each check runs in a fresh spawned process that
starts a 2-CPU local Ray and shuts it down: an exception in the check comes back with its
type and message, and a driver that died is reported with its exit, and tried once more
(a second death fails the test).
"""

from __future__ import annotations

import multiprocessing
import warnings
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

TIMEOUT_S = 600


def _driven(check, args):
    import ray

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    try:
        return check(*args)
    finally:
        ray.shutdown()


def _run_once(check, args):
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as pool:
        return pool.submit(_driven, check, args).result(timeout=TIMEOUT_S)


def run_in_own_driver(check, *args):
    """``check(*args)`` in a fresh process with its own local Ray; its return value.
    ``check`` and ``args`` travel by pickle (module-level functions by reference)."""
    try:
        return _run_once(check, args)
    except BrokenProcessPool:
        warnings.warn(f"the Ray driver running {check.__name__} died; once more",
                      stacklevel=2)
        return _run_once(check, args)
