"""Shared fixtures, and the rule that no test may vanish by skipping.

Everything the tests need is installed by ``pip install -e '.[dev]'``, so a skipped test
means a broken install or a broken test: the run fails (exit status 1) and names each one.
A skip that is expected on some machine would be listed in :data:`EXPECTED_SKIPS` (a
substring of its reason): only the disk-full tests, which need root to mount a tmpfs.
"""

from __future__ import annotations

import signal

import pytest

EXPECTED_SKIPS: tuple[str, ...] = (
    "needs root to mount a tmpfs",  # tests/test_disk_full.py: CI runs as root, so it runs
)


def pytest_configure(config):
    """Children of a run started with SIGINT ignored (a non-interactive shell's background
    job) inherit it ignored, and a ``pilot`` child then never sees Ctrl-C: the tests that
    send it one would fail for the launch, not the code. A handler is reset to the default on
    exec, so installing Python's own here gives each child the default disposition."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


@pytest.fixture(scope="session")
def small_store(tmp_path_factory):
    """Two expert episodes on the quadrotor training arena (seeds 0, 1)."""
    from pilot.rollout import CollectConfig, collect

    out = tmp_path_factory.mktemp("store") / "q.zarr"
    collect(CollectConfig(episodes=2, out=str(out), progress=False))
    return out


@pytest.fixture(scope="session")
def walls_store(tmp_path_factory):
    """Two expert episodes in varied-walls (2–3 walls in every scene; seeds 0, 1)."""
    from pilot.rollout import CollectConfig, collect

    out = tmp_path_factory.mktemp("walls") / "w.zarr"
    collect(CollectConfig(episodes=2, arena="varied-walls", out=str(out), progress=False))
    return out


def _unexpected_skips(session) -> list[str]:
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    skipped = reporter.stats.get("skipped", []) if reporter is not None else []
    lines = []
    for report in skipped:
        reason = str(report.longrepr[-1]) if isinstance(report.longrepr, tuple) else ""
        if not any(expected in reason for expected in EXPECTED_SKIPS):
            lines.append(f"{report.nodeid}: {reason}")
    return lines


def pytest_sessionfinish(session, exitstatus):
    session.config.unexpected_skips = unexpected = _unexpected_skips(session)
    if unexpected and exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    unexpected = getattr(config, "unexpected_skips", [])
    if unexpected:
        terminalreporter.section("unexpected skips", red=True)
        terminalreporter.write_line(f"{len(unexpected)} test(s) skipped for a reason not in "
                                    f"tests/conftest.py EXPECTED_SKIPS (the run fails):")
        for line in unexpected:
            terminalreporter.write_line(f"  {line}")
