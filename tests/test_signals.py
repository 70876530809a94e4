"""Stop signals, for real: SIGINT (Ctrl-C) and SIGTERM sent to the process group of a running
``python -m pilot.cli evaluate`` / ``collect`` (the expert on the quadrotor's dense arena),
then ``--resume`` / the same command again; and SIGTERM / SIGINT to ``pilot demo`` and
``pilot train``.

Each evaluate / collect case asserts exit status 130, stderr exactly the one documented
line, that what was kept is intact, and that the resumed run equals an uninterrupted one,
timing fields aside (``mean_compute_ms``, ``plan_compute_s``, ``ct_ms``; the store holds
no timing).

SIGINTs are sent in the middle of an expert's QP solve: a ``sitecustomize`` on the child's
``PYTHONPATH`` (so in every process, the pool's spawn workers too) flags each running
``ExpertQP.solve`` in a shared file, and the signal goes out while one is flagged. SIGTERMs
are sent anywhere in the run. OSQP catches a SIGINT that arrives during a solve and prints
``Solver interrupted`` on *stdout* (C stdio); the expert re-raises it as KeyboardInterrupt.
That stdout line is accepted (stdout may hold nothing else); stderr is held to the one line.

``PILOT_SIGNAL_REPEATS`` (default 8) is the number of SIGINT cases, cycling through
evaluate / collect with ``--workers`` 1 and 2; four SIGTERM cases (each pairing) always run:
12 interrupts, about 2 minutes on a shared 2-core machine (8 to keep the default tier within
its few minutes; each pairing still meets two timings). The issue's check of 20 SIGINTs
is ``PILOT_SIGNAL_REPEATS=20 pytest -s tests/test_signals.py`` (``-s`` prints each case).
"""

from __future__ import annotations

import json
import mmap
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pilot.cli import main, stop_signals
from pilot.data import STEP_ARRAYS, DemoStore
from pilot.data.store import META_ARRAYS
from pilot.sim import EpisodeLog

pytestmark = pytest.mark.slow  # see pyproject: the slow tier

REPEATS = int(os.environ.get("PILOT_SIGNAL_REPEATS", "8"))
TRIALS, EPISODES = 4, 3
PAIRINGS = [("evaluate", 1), ("collect", 1), ("evaluate", 2), ("collect", 2)]
CASES = ([(*PAIRINGS[i % 4], "SIGINT", i) for i in range(REPEATS)]
         + [(*pairing, "SIGTERM", REPEATS + i) for i, pairing in enumerate(PAIRINGS)])
TRIAL_TIMING = {"mean_compute_ms"}  # trials.jsonl
LOG_TIMING = {"plan_compute_s"}  # trials/<seed>.npz
SUMMARY_TIMING = {"ct_ms"}  # summary.json
SLOTS = 4096  # one per process, by pid % SLOTS
# the shared file: a "solving" byte per slot, an "OSQP caught a SIGINT" byte per slot, then
# a uint32 count of started solves per slot
FLAGS_SIZE = 6 * SLOTS
SITECUSTOMIZE = '''"""tests/test_signals.py: flag the expert's running QP solves in a file."""
import mmap, os
if os.environ.get("PILOT_TEST_SOLVE_FLAGS"):
    from pilot.expert import qp as _qp

    with open(os.environ["PILOT_TEST_SOLVE_FLAGS"], "r+b") as _file:
        _flags = mmap.mmap(_file.fileno(), 0)
    _slots = len(_flags) // 6
    _slot, _solve = os.getpid() % _slots, _qp.ExpertQP.solve
    _count = memoryview(_flags)[2 * _slots + 4 * _slot:2 * _slots + 4 * _slot + 4].cast("I")

    def _flagged_solve(self, *args, **kwargs):
        _count[0] += 1
        _flags[_slot] = 1
        try:
            return _solve(self, *args, **kwargs)
        except KeyboardInterrupt as err:
            if "OSQP" in str(err):
                _flags[_slots + _slot] = 1
            raise
        finally:
            _flags[_slot] = 0

    _qp.ExpertQP.solve = _flagged_solve
'''
KEPT = {"evaluate": "finished trials are kept in {out}; re-run with --resume to complete them",
        "collect": "committed episodes are kept in {out}; re-run the same command to resume"}


def command(name: str, out: Path, workers: int) -> list[str]:
    """A small run of the expert on the quadrotor's dense arena."""
    args = [name, "--platform", "quadrotor", "--arena", "dense", "--workers", str(workers),
            "--out", str(out), "--no-progress"]
    if name == "evaluate":
        return [*args, "--planner", "expert", "--trials", str(TRIALS), "--seed", "1000"]
    return [*args, "--episodes", str(EPISODES), "--seed", "0"]


def finished(name: str, out: Path) -> int:
    """Trials (evaluate) or committed episodes (collect) so far; 0 while there are none."""
    try:
        if name == "evaluate":
            return len((out / "trials.jsonl").read_text().splitlines())
        return json.loads((out / "zarr.json").read_text())["attributes"]["committed"][
            "episodes"]
    except (OSError, KeyError, ValueError):
        return 0


# --- what a run produced, timing fields aside ------------------------------------------
def evaluation(out: Path) -> dict:
    rows = [{k: v for k, v in json.loads(line).items() if k not in TRIAL_TIMING}
            for line in (out / "trials.jsonl").read_text().splitlines()]
    logs = {}
    for row in rows:
        with np.load(out / "trials" / f"{row['seed']}.npz") as data:
            logs[row["seed"]] = {k: data[k] for k in data.files if k not in LOG_TIMING}
    summary = json.loads((out / "summary.json").read_text())
    return {"rows": rows, "logs": logs,
            "summary": {k: v for k, v in summary.items() if k not in SUMMARY_TIMING}}


def store_contents(out: Path) -> dict:
    store = DemoStore(out)
    arrays = {name: store.read(name) for name in (*STEP_ARRAYS, *META_ARRAYS)}
    attrs = {k: store.attrs[k] for k in ("config", "committed", "bounds", "stats_sums")}
    return {"arrays": arrays, "attrs": attrs}


def store_bytes(out: Path) -> dict[str, bytes]:
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("*"))
            if p.is_file()}


def assert_same_evaluation(out: Path, reference: dict) -> None:
    got = evaluation(out)
    assert got["rows"] == reference["rows"]
    assert got["summary"] == reference["summary"]
    assert sorted(got["logs"]) == sorted(reference["logs"])
    for seed, arrays in reference["logs"].items():
        assert sorted(got["logs"][seed]) == sorted(arrays), seed
        for name, value in arrays.items():
            assert np.array_equal(got["logs"][seed][name], value), (seed, name)


def assert_same_store(out: Path, reference: dict, reference_bytes: dict) -> None:
    got = store_contents(out)
    assert got["attrs"] == reference["attrs"]
    for name, value in reference["arrays"].items():
        assert got["arrays"][name].dtype == value.dtype, name
        assert np.array_equal(got["arrays"][name], value), name
    assert DemoStore(out).check() == []
    assert store_bytes(out) == reference_bytes  # the store's bytes too, as after a SIGKILL


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """Uninterrupted runs (in this process, ``--workers 1``: results do not depend on it)."""
    root = tmp_path_factory.mktemp("reference")
    assert main(command("evaluate", root / "evaluate", 1)) == 0
    assert main(command("collect", root / "q.zarr", 1)) == 0
    return {"root": root, "evaluate": evaluation(root / "evaluate"),
            "collect": store_contents(root / "q.zarr"),
            "collect_bytes": store_bytes(root / "q.zarr")}


def interrupt(run_dir: Path, args: list[str], name: str, signame: str, extra_solves: int):
    """Start ``pilot`` on ``args``, send ``signame`` to its process group ``extra_solves``
    solves after its first trial or episode (SIGINT: inside a solve), and wait for it.
    Returns (process, stdout, stderr, wall s, whether OSQP caught it in a solve), or None
    when the run finished before the signal could reach it (nothing was tested)."""
    out = Path(args[args.index("--out") + 1])
    (run_dir / "site").mkdir()
    (run_dir / "site" / "sitecustomize.py").write_text(SITECUSTOMIZE)
    flags_path = run_dir / "solve-flags"
    flags_path.write_bytes(bytes(FLAGS_SIZE))
    env = {**os.environ, "PILOT_TEST_SOLVE_FLAGS": str(flags_path),
           "PYTHONPATH": os.pathsep.join([str(run_dir / "site"),
                                          *filter(None, [os.environ.get("PYTHONPATH")])])}
    with open(flags_path, "r+b") as file:
        flags = mmap.mmap(file.fileno(), 0)

    def solves() -> int:  # started so far, in every process
        return int(np.frombuffer(flags, np.uint32, SLOTS, 2 * SLOTS).sum())

    started = time.monotonic()
    process = subprocess.Popen([sys.executable, "-m", "pilot.cli", *args], env=env,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while (finished(name, out) < 1 and process.poll() is None
               and time.monotonic() < deadline):
            time.sleep(0.01)
        # a few solves into what follows the first trial or episode (at least 82 solves) ...
        target = solves() + extra_solves
        while solves() < target and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.001)
        if signame == "SIGINT":  # ... in the middle of a solve (3 ms on average)
            while (flags.find(b"\x01", 0, SLOTS) < 0 and process.poll() is None
                   and time.monotonic() < deadline):
                pass
        if process.poll() is not None:
            process.communicate()
            return None
        os.killpg(process.pid, getattr(signal, signame))
        stdout, stderr = process.communicate(timeout=60)
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    in_solve = flags.find(b"\x01", SLOTS, 2 * SLOTS) >= 0
    flags.close()
    if process.returncode == 0 and finished(name, out) == (
            TRIALS if name == "evaluate" else EPISODES):
        return None  # it exited between the last check and the signal
    return process, stdout, stderr, time.monotonic() - started, in_solve


@pytest.mark.parametrize(("name", "workers", "signame", "index"), CASES,
                         ids=[f"{n}-w{w}-{s}-{i}" for n, w, s, i in CASES])
def test_a_stop_signal_mid_run_exits_130_and_resumes_to_the_uninterrupted_result(
        tmp_path, references, name, workers, signame, index):
    # a run that finishes before the signal tests nothing: it is tried again, sooner
    for attempt, extra in enumerate((random.Random(index).randrange(16), 0, 0)):
        run_dir = tmp_path / f"attempt{attempt}"
        run_dir.mkdir()
        out = run_dir / ("evaluate" if name == "evaluate" else "q.zarr")
        args = command(name, out, workers)
        interrupted = interrupt(run_dir, args, name, signame, extra)
        if interrupted is not None:
            break
    assert interrupted is not None, "three runs each ended before they could be interrupted"
    process, stdout, stderr, stopped_s, in_solve = interrupted
    assert process.returncode == 130, stderr
    line = f"pilot: interrupted; {KEPT[name].format(out=out)}"
    print(f"{name} --workers {workers} {signame}: exit 130 after {stopped_s:.1f} s"
          f"{', OSQP caught it in a solve' if in_solve else ''}"
          f"{'' if stderr.splitlines() == [line] else ', MORE ON STDERR'}")

    kept = finished(name, out)
    total = TRIALS if name == "evaluate" else EPISODES
    assert 1 <= kept <= total  # (all kept: the signal came while the last one was written)
    if name == "evaluate":  # every recorded trial is intact and nothing else was left
        assert kept == total or not (out / "summary.json").exists()
        for row in (out / "trials.jsonl").read_text().splitlines():
            EpisodeLog.load_npz(out / "trials" / f"{json.loads(row)['seed']}.npz")
        assert not list((out / "trials").glob("*.tmp"))
        assert main([*args, "--resume"]) == 0
        assert_same_evaluation(out, references["evaluate"])
    else:
        assert DemoStore(out).check() == []
        assert main(args) == 0
        assert_same_store(out, references["collect"], references["collect_bytes"])
    print(f"  {kept}/{total} kept; resumed to the uninterrupted result")
    # last, so that a failure here still shows that the results were right
    assert stderr.splitlines() == [line]
    assert set(stdout.splitlines()) <= {"Solver interrupted"}, stdout


@pytest.fixture
def default_handlers():
    """SIGINT and SIGTERM as a fresh ``pilot`` process has them (a Ray instance that an
    earlier test started in this process installs its own SIGTERM handler, which
    ``stop_signals`` rightly leaves alone), restored afterwards."""
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    yield
    for sig, handler in saved.items():
        signal.signal(sig, handler)


def test_sigterm_raises_keyboard_interrupt_once_and_the_handlers_come_back(default_handlers):
    before = signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt), stop_signals():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
    with pytest.raises(KeyboardInterrupt), stop_signals():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)
    with stop_signals():  # a second signal while the command stops is ignored
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)
        except KeyboardInterrupt:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.1)
    assert (signal.getsignal(signal.SIGINT), signal.getsignal(signal.SIGTERM)) == before


def unawaited_zarr_coroutine_warnings() -> list[str]:
    """What dropping one of zarr's sync-call coroutines unrun (as a stop signal between
    its creation and its start does) warns, as messages."""
    import asyncio
    import gc
    import warnings

    from zarr.core.sync import _runner

    inner = asyncio.sleep(0)
    with warnings.catch_warnings(record=True) as caught:
        warnings.filterwarnings("always", append=True)  # the filters before it still rule
        outer = _runner(inner)
        del outer
        gc.collect()
    inner.close()
    return [str(w.message) for w in caught]


def test_an_interrupted_zarr_call_warns_nothing_while_a_command_runs(default_handlers):
    # CI runs 2026-12-20: `pilot collect --workers 2` under SIGINT printed such a warning
    # (`_runner`, then `AsyncArray.resize`) after its one line (above: stderr is that line)
    assert any("_runner" in m for m in unawaited_zarr_coroutine_warnings())
    with stop_signals():
        assert not any("_runner" in m for m in unawaited_zarr_coroutine_warnings())


def live_members(pgid: int) -> list[int]:
    """The processes of group ``pgid`` that are not zombies (Linux /proc; [] elsewhere)."""
    members = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            members.append(int(stat.parent.name))
    return members


def run_until(args: list[str], ready, signum: int, group: bool) -> subprocess.CompletedProcess:
    """Start ``python -m pilot.cli ARGS`` in a session of its own; once ``ready()``, send
    ``signum`` to its process group or to it alone; return what it printed."""
    process = subprocess.Popen([sys.executable, "-m", "pilot.cli", *args],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while not ready() and process.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert process.poll() is None, "the run ended before it could be interrupted"
        (os.killpg if group else os.kill)(process.pid, signum)
        stdout, stderr = process.communicate(timeout=60)
        deadline = time.monotonic() + 10
        while live_members(process.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert live_members(process.pid) == [], "its workers outlived it"
    finally:
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
            process.wait()
    return subprocess.CompletedProcess(args, process.returncode, stdout, stderr)


def test_sigterm_to_pilot_demo_alone_stops_it_and_its_workers(tmp_path):
    out = tmp_path / "demo"
    result = run_until(["demo", "--out", str(out), "--trials", "2", "--workers", "2",
                        "--no-progress"], lambda: finished("evaluate", out / "expert") >= 1,
                       signal.SIGTERM, group=False)
    assert result.returncode == 130, result.stderr
    assert result.stderr.splitlines() == [
        f"pilot: interrupted; nothing is kept (pilot demo has no resume; running it again "
        f"replaces {out})"]
    assert not (out / "summary.json").exists()


def test_sigint_to_pilot_train_keeps_its_finished_epochs(tmp_path, references):
    out = tmp_path / "run"
    history = out / "history.jsonl"
    result = run_until(["train", "--config", "pilot-paper", "--dataset",
                        str(references["root"] / "q.zarr"), "--out", str(out), "--epochs",
                        "100", "--no-progress"],
                       lambda: history.exists() and len(history.read_text().splitlines()) >= 1,
                       signal.SIGINT, group=True)
    assert result.returncode == 130, result.stderr
    assert result.stderr.splitlines() == [
        f"pilot: interrupted; finished epochs are kept in {out}; re-run with --resume to "
        f"continue"]
    assert (out / "train_state.pt").exists()
    assert 1 <= len(history.read_text().splitlines()) < 100
