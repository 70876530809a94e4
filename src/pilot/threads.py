"""How many threads an in-process kernel may use: one, unless the user says more.

A parallel numba kernel waits for its slowest thread at every join: on this project's
2-core machine, beside another process whose OpenMP threads spin, a 64×112 depth render
took 0.47 ms on one thread and 8.0 ms on two (``benchmarks/bench_load.py``,
``benchmarks/results/bench_load.json``).
An onboard computer is never idle, so every kernel runs serially unless the setting below
allows threads, and even then only above its measured crossover size (the
``*_PARALLEL_MIN`` constants in :mod:`pilot.world.kernels`).

The setting: the environment variable ``PILOT_KERNEL_THREADS`` (an integer ≥ 1; default 1),
or ``pilot --kernel-threads N`` for one command, or :func:`set_kernel_threads` in a
program. Pool workers always run one thread each (:mod:`pilot.parallel`), since the pool
already puts one process on each core. The student's onnxruntime and torch sessions take
their own ``threads`` planner option (default 1).
"""

from __future__ import annotations

import os

from pilot.domain import Domain
from pilot.errors import ConfigError

ENV = "PILOT_KERNEL_THREADS"
MAX_THREADS = 1024
#: the domain of the setting (``pilot --kernel-threads``)
THREADS = Domain(ge=1, le=MAX_THREADS, kind="computational",
                 note="numba threads an in-process kernel may use")

_override: int | None = None  # set_kernel_threads; wins over the environment


def _parse(raw: str, what: str) -> int:
    try:
        value = int(raw)
    except ValueError:
        value = 0
    if not 1 <= value <= MAX_THREADS or str(value) != raw.strip():
        raise ConfigError(f"{what} must be an integer in [1, {MAX_THREADS}], got {raw!r}")
    return value


def set_kernel_threads(threads: int | None) -> None:
    """Allow ``threads`` numba threads in this process (``None``: back to the environment)."""
    global _override
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int)
                                or not 1 <= threads <= MAX_THREADS):
        raise ConfigError(f"kernel threads must be an integer in [1, {MAX_THREADS}], "
                          f"got {threads!r}")
    _override = threads


def kernel_threads() -> int:
    """The threads a kernel may use now: the override, else ``$PILOT_KERNEL_THREADS``, else 1."""
    if _override is not None:
        return _override
    raw = os.environ.get(ENV)
    return 1 if raw is None else _parse(raw, f"${ENV}")


def parallel(work_items: int, crossover: int) -> bool:
    """Whether a kernel over ``work_items`` items should run its parallel form: only when
    threads are allowed and the batch reaches the kernel's measured ``crossover``. When it
    should, the calling thread's numba thread count is set to the allowed number (at most
    numba's pool)."""
    threads = kernel_threads()
    if threads <= 1 or work_items < crossover:
        return False
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
    return True
