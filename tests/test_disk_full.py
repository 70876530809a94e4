"""A full disk: one line, exit 2, the last good state intact and resumable.

Each run writes into a small tmpfs (mounted here; that needs root, as CI has), runs out of
space part-way, and must then say so in one line; its directory, copied to a disk with
room, must resume to the results of a run that never ran out of space.
"""

from __future__ import annotations

import contextlib
import json
import shutil
import subprocess

import pytest

from pilot.cli import main

pytestmark = pytest.mark.slow  # see pyproject: the slow tier

#: the skip reason when a tmpfs cannot be mounted (listed in conftest's EXPECTED_SKIPS)
NO_TMPFS = "needs root to mount a tmpfs"


@contextlib.contextmanager
def small_disk(path, size_kib: int):
    path.mkdir()
    mounted = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size_kib}k", "tmpfs",
                              str(path)], capture_output=True)
    if mounted.returncode:
        pytest.skip(NO_TMPFS)
    try:
        yield path
    finally:
        subprocess.run(["umount", str(path)], check=True)


def _lines_without_timing(path):
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    return [{k: v for k, v in row.items() if "compute" not in k and not k.endswith("_s")}
            for row in rows]


def test_evaluate_on_a_full_disk_is_one_line_and_resumes(tmp_path, capsys):
    args = ["evaluate", "--planner", "straight", "--arena", "sparse", "--trials", "12",
            "--vehicle-option", "mode=point_mass", "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "clean")]) == 0
    with small_disk(tmp_path / "disk", 256) as disk:
        assert main([*args, "--out", str(disk / "e")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("pilot: error: ")
        assert "No space left on device" in err[0]
        shutil.copytree(disk / "e", tmp_path / "moved")
    kept = _lines_without_timing(tmp_path / "moved" / "trials.jsonl")
    assert 0 < len(kept) < 12  # it ran out part-way, and kept what it had finished
    assert not list((tmp_path / "moved" / "trials").glob("*.tmp"))
    assert main([*args, "--resume", "--out", str(tmp_path / "moved")]) == 0
    assert (_lines_without_timing(tmp_path / "moved" / "trials.jsonl")
            == _lines_without_timing(tmp_path / "clean" / "trials.jsonl"))


def test_collect_on_a_full_disk_is_one_line_and_resumes(tmp_path, capsys):
    from pilot.data import STEP_ARRAYS, DemoStore

    args = ["collect", "--episodes", "3", "--vehicle-option", "mode=point_mass",
            "--no-progress"]
    assert main([*args, "--out", str(tmp_path / "clean.zarr")]) == 0
    with small_disk(tmp_path / "disk", 1024) as disk:
        assert main([*args, "--out", str(disk / "c.zarr")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("pilot: error: ")
        shutil.copytree(disk, tmp_path / "moved", ignore=shutil.ignore_patterns("lost+found"))
    moved = tmp_path / "moved" / "c.zarr"
    assert DemoStore(moved).committed.episodes < 3
    assert main([*args, "--out", str(moved)]) == 0  # the same command resumes
    clean, resumed = DemoStore(tmp_path / "clean.zarr"), DemoStore(moved)
    assert resumed.committed == clean.committed
    for name in STEP_ARRAYS:
        assert (resumed.read(name) == clean.read(name)).all(), name
