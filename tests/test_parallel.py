"""pilot.parallel.map_unordered: the same results as a serial map for any worker count and
either executor, yielded as they finish; worker errors surface; closing cancels the rest."""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path

import numpy as np
import pytest

from pilot.parallel import EXECUTORS, map_unordered
from ray_driver import run_in_own_driver


# --- jobs (module level: the spawn pool pickles them by reference) ---------------------
def draw(seed: int, scale: float) -> tuple[int, float, list[float]]:
    """A deterministic result that depends on both arguments."""
    return seed, scale, (scale * np.random.default_rng(seed).normal(size=3)).tolist()


def whereabouts(job: int) -> tuple[int, int, str | None, int]:
    """The job, the process that ran it, its OMP_NUM_THREADS and numba's thread count."""
    import numba

    return job, os.getpid(), os.environ.get("OMP_NUM_THREADS"), numba.get_num_threads()


def fails_on(job: int, bad: int) -> int:
    if job == bad:
        raise ValueError(f"job {job} is bad")
    return job


def wait_for(path: str, result: str) -> str:
    """Return ``result`` once ``path`` exists (60 s at most, so a broken test cannot hang)."""
    deadline = time.monotonic() + 60
    while not Path(path).exists():
        if time.monotonic() > deadline:
            raise TimeoutError(path)
        time.sleep(0.01)
    return result


def immediately(result: str) -> str:
    return result


def mark_and_sleep(directory: str, job: int) -> int:
    """Leave a file named after the job when it starts, then take a while."""
    (Path(directory) / f"{job}.started").touch()
    time.sleep(0.3)
    return job


JOBS = [(seed, 0.5 + seed) for seed in range(7)]


def serial(fn, jobs):
    return [fn(*job) for job in jobs]


def test_executors_are_the_documented_two():
    assert EXECUTORS == ("process", "ray")


@pytest.mark.parametrize("workers", [1, 2, 3])
def test_results_equal_a_serial_map_for_any_worker_count(workers):
    results = list(map_unordered(draw, JOBS, workers=workers))
    assert len(results) == len(JOBS)  # every job once, none twice
    assert sorted(results) == sorted(serial(draw, JOBS))


def test_more_workers_than_jobs_and_no_jobs():
    assert sorted(map_unordered(draw, JOBS[:2], workers=4)) == sorted(serial(draw, JOBS[:2]))
    assert list(map_unordered(draw, [], workers=1)) == []
    assert list(map_unordered(draw, [], workers=2)) == []


def test_one_worker_runs_lazily_in_this_process_in_job_order():
    calls = []

    def record(x):  # a closure: it could not be pickled, so it must run here
        calls.append(x)
        return x, os.getpid()

    it = map_unordered(record, [(i,) for i in range(5)], workers=1)
    assert calls == []  # nothing runs before the first result is asked for
    assert next(it) == (0, os.getpid())
    assert next(it) == (1, os.getpid())
    it.close()
    assert calls == [0, 1]  # closing cancels what has not started
    assert list(map_unordered(record, [(i,) for i in range(3)])) == [
        (i, os.getpid()) for i in range(3)]


def test_a_pool_runs_in_other_processes_with_one_thread_each():
    results = list(map_unordered(whereabouts, [(i,) for i in range(6)], workers=2))
    assert sorted(r[0] for r in results) == list(range(6))
    pids = {r[1] for r in results}
    assert os.getpid() not in pids and 1 <= len(pids) <= 2
    parent_omp = os.environ.get("OMP_NUM_THREADS")  # inherited if set, else set to 1
    assert all(r[2] == (parent_omp or "1") for r in results)
    assert all(r[3] == 1 for r in results)  # numba: one thread per worker process


def either(path: str, result: str) -> str:
    """Job "slow" waits for ``path``; job "fast" (path "") returns at once."""
    return wait_for(path, result) if path else immediately(result)


def test_results_come_in_the_order_they_finish(tmp_path):
    """The first job cannot finish before the second one's result has been received here,
    so a map that kept job order would never return."""
    flag = tmp_path / "fast-received"
    it = map_unordered(either, [(str(flag), "slow"), ("", "fast")], workers=2)
    assert next(it) == "fast"
    flag.touch()
    assert next(it) == "slow"
    assert list(it) == []


@pytest.mark.parametrize("workers", [1, 2])
def test_an_error_in_a_job_surfaces_with_its_type_and_message(workers):
    jobs = [(i, 3) for i in range(6)]
    with pytest.raises(ValueError, match="job 3 is bad"):
        list(map_unordered(fails_on, jobs, workers=workers))


def test_closing_a_pool_iterator_cancels_the_jobs_not_started(tmp_path):
    jobs = [(str(tmp_path), i) for i in range(16)]
    with contextlib.closing(map_unordered(mark_and_sleep, jobs, workers=2)) as it:
        first = next(it)
    assert 0 <= first < 16
    # the pool is shut down on close (running jobs finish, queued ones are cancelled)
    started = len(list(tmp_path.glob("*.started")))
    assert 1 <= started < len(jobs)
    time.sleep(0.5)  # nothing more starts after the iterator is closed
    assert len(list(tmp_path.glob("*.started"))) == started


# --- Ray: each check in its own driver process (tests/ray_driver.py) ------------------
def draws_and_errors_like_a_serial_map():
    # Ray's workers do not see this test module: local functions travel by value
    def draw_here(seed, scale):
        return seed, scale, (scale * np.random.default_rng(seed).normal(size=3)).tolist()

    def fails_here(job, bad):
        if job == bad:
            raise ValueError(f"job {job} is bad")
        return job

    results = list(map_unordered(draw_here, JOBS, executor="ray"))
    assert len(results) == len(JOBS)
    assert sorted(results) == sorted(serial(draw, JOBS))
    with pytest.raises(ValueError, match="job 2 is bad"):
        list(map_unordered(fails_here, [(i, 2) for i in range(4)], executor="ray"))
    assert list(map_unordered(draw_here, [], executor="ray")) == []


def yields_in_the_order_jobs_finish(directory):
    flag = Path(directory) / "fast-received"

    def either(path, result):
        deadline = time.monotonic() + 60
        while path and not os.path.exists(path):
            if time.monotonic() > deadline:
                raise TimeoutError(path)
            time.sleep(0.01)
        return result

    it = map_unordered(either, [(str(flag), "slow"), ("", "fast")], executor="ray")
    assert next(it) == "fast"
    flag.touch()
    assert next(it) == "slow"
    assert list(it) == []


def closing_cancels_the_jobs_not_started(directory):
    def mark_and_sleep_here(directory, job):
        import pathlib
        import time as time_

        (pathlib.Path(directory) / f"{job}.started").touch()
        time_.sleep(0.3)
        return job

    jobs = [(directory, i) for i in range(20)]
    with contextlib.closing(map_unordered(mark_and_sleep_here, jobs, executor="ray")) as it:
        assert 0 <= next(it) < 20
    # uncancelled, 2 CPUs at 0.3 s a job would start ~10 more in this time (measured: 12
    # started without the cancel, 3-4 with it)
    time.sleep(1.5)
    return len(list(Path(directory).glob("*.started")))


def refuses_an_unreachable_address_with_ray_running():
    from pilot.errors import ConfigError

    with pytest.raises(ConfigError, match=r"cannot reach a Ray cluster at 127\.0\.0\.1:1 "):
        list(map_unordered(abs, [(-1,)], executor="ray", ray_address="127.0.0.1:1"))


@pytest.mark.slow
def test_ray_equals_a_serial_map_and_surfaces_errors():
    run_in_own_driver(draws_and_errors_like_a_serial_map)


@pytest.mark.slow
def test_ray_yields_in_the_order_jobs_finish(tmp_path):
    run_in_own_driver(yields_in_the_order_jobs_finish, str(tmp_path))


@pytest.mark.slow
def test_closing_a_ray_iterator_cancels_the_jobs_not_started(tmp_path):
    assert 1 <= run_in_own_driver(closing_cancels_the_jobs_not_started, str(tmp_path)) <= 8


@pytest.mark.slow
def test_an_unreachable_address_is_refused_even_with_ray_running():
    run_in_own_driver(refuses_an_unreachable_address_with_ray_running)


def test_an_unknown_executor_is_refused():
    from pilot.errors import ConfigError

    with pytest.raises(ConfigError, match="unknown executor 'bogus'"):
        list(map_unordered(abs, [(-1,)], executor="bogus"))


# --- a Ray address that cannot be reached: one line, at once, before Ray logs anything ---
def test_an_unreachable_ray_address_is_one_line_without_rays_logging(capfd):
    from pilot.errors import ConfigError

    start = time.monotonic()
    with pytest.raises(ConfigError) as info:
        list(map_unordered(abs, [(-1,)], executor="ray", ray_address="127.0.0.1:1"))
    assert time.monotonic() - start < 5  # Ray itself retries for minutes
    assert str(info.value) == ("cannot reach a Ray cluster at 127.0.0.1:1 (Connection "
                               "refused); start one (ray start --head) or leave out "
                               "--ray-address for a local instance")
    captured = capfd.readouterr()
    assert captured.err == "" and captured.out == ""  # not one line of Ray's


@pytest.mark.parametrize("address", ["nonsense", "127.0.0.1", "127.0.0.1:0",
                                     "127.0.0.1:99999", ":6379", "127.0.0.1:http",
                                     "ray://", "[::1]"])
def test_a_malformed_ray_address_is_one_line(address):
    from pilot.errors import ConfigError
    from pilot.parallel import check_ray_address

    with pytest.raises(ConfigError, match=r"is not host:port \(e.g. 127.0.0.1:6379\)"):
        check_ray_address(address)


def test_a_reachable_address_passes_the_check():
    import socket

    from pilot.parallel import check_ray_address

    with socket.create_server(("127.0.0.1", 0)) as server:
        port = server.getsockname()[1]
        check_ray_address(f"127.0.0.1:{port}")
        check_ray_address(f"ray://127.0.0.1:{port}")
    check_ray_address(None)
    check_ray_address("auto")  # resolved by Ray itself


def test_what_ray_init_refuses_is_one_line():
    from pilot.errors import ConfigError
    from pilot.parallel import _init_ray

    class Refusing:
        @staticmethod
        def init(**kwargs):
            raise ConnectionError("Could not find any running Ray instance.\n  Please "
                                  "specify the one to connect to.")

    with pytest.raises(ConfigError) as info:
        _init_ray(Refusing, "auto")
    assert str(info.value) == ("cannot start Ray on auto: Could not find any running Ray "
                               "instance. Please specify the one to connect to.")


@pytest.mark.slow
def test_starting_ray_keeps_the_callers_sigterm_handler():
    """Ray's driver installs a SIGTERM handler that exits at once; pilot's (stop as on
    Ctrl-C, one line, exit 130) must survive it."""
    import signal
    import sys

    from pilot.parallel import _init_ray

    class RayThatTakesSigterm:
        def init(self, **kwargs):
            signal.signal(signal.SIGTERM, lambda *args: sys.exit(15))

    def ours(*args):
        return None

    saved = signal.signal(signal.SIGTERM, ours)
    try:
        _init_ray(RayThatTakesSigterm(), None)
        assert signal.getsignal(signal.SIGTERM) is ours
    finally:
        signal.signal(signal.SIGTERM, saved)
