"""pilot collect and the demonstration store: commit, resume, refusal, corruption, Ray."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from pilot.cli import main
from pilot.data import DatasetError, DemoStore
from pilot.data.schema import OUTCOMES
from pilot.errors import ConfigError
from pilot.rollout import CollectConfig, collect
from pilot.rollout.collect import collect_episode
from ray_driver import run_in_own_driver


def store_bytes(path: Path) -> dict[str, bytes]:
    return {str(f.relative_to(path)): f.read_bytes() for f in sorted(path.rglob("*"))
            if f.is_file()}


def config(out: Path, episodes: int = 3, **kw) -> CollectConfig:
    return CollectConfig(episodes=episodes, out=str(out), progress=False, **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> Path:
    """An uninterrupted 3-episode collection."""
    out = tmp_path_factory.mktemp("ref") / "q.zarr"
    collect(config(out))
    return out


def test_store_holds_every_episode_in_order(reference):
    store = DemoStore(reference)
    ends = store.episode_ends()
    assert store.committed.episodes == 3 and ends[-1] == store.committed.steps
    assert np.all(np.diff(np.concatenate([[0], ends])) > 0)
    assert store.read("episode_seed").tolist() == [0, 1, 2]
    assert set(store.read("episode_outcome")) <= set(range(len(OUTCOMES)))
    assert store.check() == []
    # time restarts at each episode boundary
    t = store.read("time_s")
    assert np.all(t[np.concatenate([[0], ends[:-1]])] == 0)
    # the recorded control points start at the vehicle (relative frame)
    points = store.read("control_points_h")
    assert np.abs(points[:, 0, 0]).max() < 1e-4
    info = store.info()
    assert info["episodes"] == 3 and info["bytes_per_step"] > 0


def test_recorded_halfspaces_hold_for_the_expert_plan(reference):
    """Cross-check of the frame change: the expert's own plan, evaluated in the body frame,
    meets its stored body-frame half-spaces (up to the slack it was allowed)."""
    from pilot.geometry.bezier import PiecewiseBezier

    store = DemoStore(reference)
    points = store.read("control_points_h")
    normals, offsets = store.read("halfspace_normals_h"), store.read("halfspace_offsets_h")
    times = np.arange(1, 16) * 0.1
    margins = []
    for t in range(0, len(points), 7):
        p = PiecewiseBezier(points[t].astype(float), 0.5).position(times)  # [H, 3]
        used = np.any(normals[t] != 0, axis=-1)
        margins.append((np.einsum("hkn,hn->hk", normals[t], p) - offsets[t])[used])
    # d_s = 0.75 m is soft: the slack may eat part of it, never all of it (collision radius)
    assert np.concatenate(margins).min() > -0.75 + 0.15


@pytest.mark.slow
def test_resume_after_a_crash_before_commit_equals_an_uninterrupted_run(tmp_path, reference,
                                                                       monkeypatch):
    out = tmp_path / "q.zarr"
    collect(config(out, episodes=1))
    # episode 1 writes its arrays, then "dies" before its commit record
    store = DemoStore(out, mode="r+")

    def crash(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(store, "_commit", crash)
    with pytest.raises(KeyboardInterrupt):
        store.append(collect_episode(config(out), 1))
    assert DemoStore(out).committed.episodes == 1  # readers see the committed one only
    monkeypatch.undo()
    collect(config(out))
    assert store_bytes(out) == store_bytes(reference)


@pytest.mark.slow
def test_resume_after_sigkill_equals_an_uninterrupted_run(tmp_path, reference):
    out = tmp_path / "q.zarr"
    cmd = [sys.executable, "-m", "pilot.cli", "collect", "--episodes", "3", "--out", str(out),
           "--no-progress"]
    process = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    while time.time() < deadline:  # kill it once it has committed something
        try:
            if json.loads((out / "zarr.json").read_text())["attributes"]["committed"][
                    "episodes"] >= 1:
                break
        except (OSError, KeyError, ValueError):
            pass
        time.sleep(0.05)
    time.sleep(0.3)  # somewhere inside the next episode
    process.send_signal(signal.SIGKILL)
    process.wait()
    partial = DemoStore(out)
    assert 1 <= partial.committed.episodes <= 3
    assert partial.check() == []
    assert main(cmd[3:]) == 0
    assert store_bytes(out) == store_bytes(reference)


@pytest.mark.slow
def test_worker_count_does_not_change_the_store(tmp_path, reference):
    out = tmp_path / "q.zarr"
    collect(config(out, workers=2))
    assert store_bytes(out) == store_bytes(reference)


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.slow
def test_ray_executor_equals_the_process_pool(tmp_path, reference):
    out = tmp_path / "q.zarr"
    run_in_own_driver(collect, config(out, executor="ray"))
    assert store_bytes(out) == store_bytes(reference)


def test_a_store_refuses_other_settings(tmp_path, reference):
    with pytest.raises(DatasetError, match=r"other settings.*seed"):
        collect(config(reference, seed=7))
    with pytest.raises(DatasetError, match=r"other settings.*platform"):
        collect(config(reference, platform="fixedwing"))
    # the same settings and no new episodes: nothing to do, nothing changed
    before = store_bytes(reference)
    assert collect(config(reference)).collected == 0
    assert store_bytes(reference) == before


def test_a_directory_that_is_not_a_store_is_refused(tmp_path):
    (tmp_path / "notes.txt").write_text("keep me")
    with pytest.raises(DatasetError, match="not a pilot dataset"):
        collect(config(tmp_path))
    assert (tmp_path / "notes.txt").read_text() == "keep me"


def test_a_corrupt_chunk_is_named_by_check_and_the_loader(tmp_path, reference, capsys):
    import shutil

    out = tmp_path / "q.zarr"
    shutil.copytree(reference, out)
    chunk = next((out / "data" / "depth_mm" / "c").rglob("0"))
    chunk = chunk if chunk.is_file() else next(p for p in chunk.rglob("*") if p.is_file())
    data = chunk.read_bytes()
    chunk.write_bytes(data[: len(data) // 2])  # truncated
    assert main(["dataset", "check", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "check failed" in err[0] and "data/depth_mm/c/0" in err[0]
    with pytest.raises(DatasetError, match=r"q\.zarr: chunk data/depth_mm/c/0.*corrupt"):
        DemoStore(out).read("depth_mm")
    os.remove(chunk)  # missing
    assert main(["dataset", "check", str(out)]) == 2
    assert "missing" in capsys.readouterr().err


def test_dataset_cli_on_a_path_that_is_not_a_dataset(tmp_path, capsys):
    assert main(["dataset", "info", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not a pilot dataset" in err[0]


def test_a_setting_outside_its_domain_is_one_config_error(tmp_path):
    for bad, message in (({"episodes": 0}, "CollectConfig.episodes=0 is outside its domain"),
                         ({"perturb_mps": -1.0}, "perturb_mps=-1.0 is outside its domain 0 ≤ x"),
                         ({"slots": 257}, "slots=257 is outside its domain 1 ≤ x ≤ 256"),
                         ({"workers": 1025}, "workers=1025 is outside its domain"),
                         ({"seed": -1}, "seed=-1 is outside its domain"),
                         ({"workers": "2"}, "workers must be a positive integer, got '2'"),
                         ({"perturb_mps": "0.5"}, "perturb_mps must be a number")):
        with pytest.raises(ConfigError, match=message):
            config(tmp_path / "s.zarr", **bad)


def test_collect_refuses_a_planner_without_constraints(tmp_path):
    with pytest.raises(ValueError, match="only the expert"):
        collect(config(tmp_path / "s.zarr", episodes=1, planner="straight"))


def test_perturbed_collection_replays_and_records_the_expert_plan(tmp_path, reference):
    a, b = tmp_path / "a.zarr", tmp_path / "b.zarr"
    collect(config(a, episodes=1, perturb_mps=0.5))
    collect(config(b, episodes=1, perturb_mps=0.5))
    assert store_bytes(a) == store_bytes(b)  # the drift comes from the episode's seed
    flown = DemoStore(a).read("position_w")
    plain = DemoStore(reference).read("position_w")[: len(flown)]
    assert not np.allclose(flown[: len(plain)], plain[: len(flown)])  # it drifted
    # the recorded plans still start at the vehicle (the expert's own plan, not the drift)
    assert np.abs(DemoStore(a).read("control_points_h")[:, 0, 0]).max() < 1e-4
    with pytest.raises(ValueError, match="perturb_mps"):
        CollectConfig(perturb_mps=-1.0)
