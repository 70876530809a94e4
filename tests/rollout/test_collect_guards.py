"""``pilot collect`` at its boundaries: it refuses to extend a store that fails its check,
never commits a non-finite episode, takes a store spelled differently (or with its default
options written out) as the same run, and keeps every committed episode whatever goes wrong.

Most runs fly no episode: ``collect_episode`` is replaced by one that returns the
episodes of the session's ``small_store`` (seeds 0 and 1, read back from it), which
rebuild that store byte for byte.
"""

from __future__ import annotations

import importlib
import json
import os
import re
import shutil
import stat
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import zarr

from pilot.cli import main
from pilot.data import DatasetError, DemoStore
from pilot.data.schema import OUTCOMES, STEP_ARRAYS, Demonstration
from pilot.errors import ConfigError
from pilot.rollout import CollectConfig, collect
from pilot.rollout.collect import log_path, settings_content
from pilot.sim import EpisodeConfig

# the modules (pilot.rollout re-exports a function named collect)
collect_module = importlib.import_module("pilot.rollout.collect")
store_module = importlib.import_module("pilot.data.store")


def store_bytes(path: Path) -> dict[str, bytes]:
    return {str(f.relative_to(path)): f.read_bytes() for f in sorted(path.rglob("*"))
            if f.is_file()}


def config(out: Path, episodes: int = 2, **kw) -> CollectConfig:
    return CollectConfig(episodes=episodes, out=str(out), progress=False, **kw)


def recorded(path: Path, index: int) -> Demonstration:
    """Episode ``index`` of a store as the Demonstration that was appended."""
    store = DemoStore(path)
    ends = store.episode_ends()
    first = int(ends[index - 1]) if index else 0
    steps = {name: store.read(name)[first:int(ends[index])] for name in STEP_ARRAYS}
    bounds = store.bounds
    return Demonstration(seed=int(store.read("episode_seed")[index]), arena="train",
                         outcome=OUTCOMES[store.read("episode_outcome")[index]], steps=steps,
                         velocity_bound=bounds["velocity"],
                         acceleration_bound=bounds["acceleration"],
                         min_speed=bounds["min_speed"], expert_s=0.0, render_s=0.0,
                         physics_s=0.0)


@pytest.fixture(scope="module")
def episodes(small_store) -> list[Demonstration]:
    return [recorded(small_store, i) for i in range(2)]


@pytest.fixture
def replay(monkeypatch, episodes):
    """collect_episode returns the small store's episodes (``tamper(demo)`` first, if set)."""
    state = {"tamper": None, "flown": []}

    def fake(cfg, index):
        state["flown"].append(index)
        demo = episodes[index]
        demo = replace(demo, steps={k: v.copy() for k, v in demo.steps.items()})
        return state["tamper"](demo) if state["tamper"] else demo

    monkeypatch.setattr(collect_module, "collect_episode", fake)
    return state


@pytest.fixture
def one(small_store, tmp_path, episodes) -> Path:
    """A store holding the first episode of the small store (as a run of --episodes 1)."""
    out = tmp_path / "one.zarr"
    store = DemoStore.create(out, config(out).fingerprint(), episodes[0])
    store.append(episodes[0])
    return out


@pytest.fixture
def two(small_store, tmp_path) -> Path:
    out = tmp_path / "two.zarr"
    shutil.copytree(small_store, out)
    return out


def cli_error(args: list[str], capsys) -> str:
    """``pilot ARGS``: exit 2 and one stderr line, returned."""
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("pilot: error: "), err
    return err[0]


def collect_args(out, episodes: int = 2, *extra: str) -> list[str]:
    return ["collect", "--episodes", str(episodes), "--out", str(out), "--no-progress", *extra]


def write(path: Path, name: str, index, value) -> None:
    group = "meta" if name.startswith("episode_") else "data"
    zarr.open_array(path / group / name, mode="r+")[index] = value


def test_the_replayed_episodes_rebuild_the_small_store(one, replay, small_store):
    collect(config(one))
    assert replay["flown"] == [1]
    assert store_bytes(one) == store_bytes(small_store)


# --- a store that fails its check is not extended ------------------------------------------

@pytest.mark.parametrize("tamper", ["ends", "nan", "outcome", "bounds", "meta", "chunk"])
def test_collect_refuses_to_extend_a_store_that_check_flags(two, replay, capsys, tamper):
    if tamper == "ends":
        write(two, "episode_ends", 0, 0)
    elif tamper == "nan":
        write(two, "control_points_h", (3, 0, 0, 0), np.nan)
    elif tamper == "outcome":
        write(two, "episode_outcome", 0, 9)
    elif tamper == "bounds":
        doc = json.loads((two / "zarr.json").read_text())
        doc["attributes"]["bounds"]["min_speed"] = -1
        (two / "zarr.json").write_text(json.dumps(doc))
    elif tamper == "meta":
        shutil.rmtree(two / "meta")
    else:
        chunk = two / "meta/episode_seed/c/0"
        chunk.write_bytes(chunk.read_bytes()[:-3])
    before = store_bytes(two)
    for episodes in (3, 2):  # extending, or nothing left to do: refused alike
        err = cli_error(collect_args(two, episodes), capsys)
        assert f"{two}: will not extend a store that fails its check: " in err
    assert replay["flown"] == [] and store_bytes(two) == before
    assert main(["dataset", "check", str(two)]) == 2  # the same problem, named there too
    assert err.split("fails its check: ")[1].split(" (and")[0] in capsys.readouterr().err


def test_the_check_finds_a_missing_chunk(two, replay, capsys):
    (two / "data/fallback/c/0").unlink()
    before = store_bytes(two)
    assert "chunk data/fallback/c/0 is missing" in cli_error(collect_args(two, 3), capsys)
    assert store_bytes(two) == before


def test_a_corrupt_last_chunk_is_refused_before_the_truncation_rewrites_it(two, replay,
                                                                          capsys):
    chunk = next(p for p in (two / "data/accel_cmd_h/c").rglob("*") if p.is_file())
    data = bytearray(chunk.read_bytes())
    data[-1] ^= 1  # the checksum itself
    chunk.write_bytes(bytes(data))
    before = store_bytes(two)
    assert "data/accel_cmd_h/c/0/0/0 is corrupt" in cli_error(collect_args(two, 3), capsys)
    assert store_bytes(two) == before


# --- an episode that is not finite is never committed --------------------------------------

def test_a_non_finite_episode_is_refused_and_the_store_resumes(one, replay, small_store,
                                                              capsys):
    def poison(demo):
        demo.steps["velocity_h"][4, 2] = np.nan
        return demo

    replay["tamper"] = poison
    before = store_bytes(one)
    err = cli_error(collect_args(one), capsys)
    assert err == (f"pilot: error: {one}: episode seed 1: velocity_h is not finite at step 4 "
                   f"(nan as float32); refused, the store keeps its 1 committed episodes")
    assert store_bytes(one) == before
    replay["tamper"] = None
    assert main(collect_args(one)) == 0  # the same command, once the cause is gone
    assert store_bytes(one) == store_bytes(small_store)


def test_a_value_that_overflows_float32_is_refused(one, replay):
    def overflow(demo):
        demo.steps["goal_h"] = demo.steps["goal_h"].astype(np.float64)
        demo.steps["goal_h"][2, 0] = 1e39
        return demo

    replay["tamper"] = overflow
    with pytest.raises(DatasetError, match=r"goal_h is not finite at step 2 \(1e\+39 as float32"):
        collect(config(one))
    assert DemoStore(one).committed.episodes == 1 and DemoStore(one).check() == []


def test_a_first_episode_of_another_seed_creates_no_store(tmp_path, episodes):
    out = tmp_path / "new.zarr"
    with pytest.raises(DatasetError, match="episode seed 1: the store's next episode has "
                                           "seed 0; refused, nothing was written"):
        DemoStore.create(out, config(out).fingerprint(), episodes[1])
    assert not out.exists()


def test_a_non_finite_first_episode_creates_no_store(tmp_path, replay, capsys):
    def poison(demo):
        demo.steps["halfspace_offsets_h"][0, 1, 2] = -np.inf
        return demo

    replay["tamper"] = poison
    out = tmp_path / "new.zarr"
    err = cli_error(collect_args(out), capsys)
    assert "episode seed 0: halfspace_offsets_h is not finite at step 0" in err
    assert "nothing was written" in err and not out.exists()


def test_a_nan_depth_frame_is_refused_by_the_recorder(tmp_path, monkeypatch, capsys):
    """The uint16 depth array cannot hold a NaN (the cast would read it as an invalid
    pixel): the recorder refuses the frame, naming seed and step."""
    from pilot.sensors import DepthCamera

    original = DepthCamera.render

    def render(self, *args, **kwargs):
        depth = original(self, *args, **kwargs)
        depth[3, 4] = np.nan
        return depth

    monkeypatch.setattr(DepthCamera, "render", render)
    out = tmp_path / "d.zarr"
    err = cli_error(collect_args(out, 1), capsys)
    assert "episode seed 0: depth_m is not finite at step 0 (1 pixels)" in err
    assert not out.exists()


@pytest.mark.parametrize(("tamper", "message"), [
    (lambda d: replace(d, seed=5), "episode seed 5: the store's next episode has seed 1"),
    (lambda d: replace(d, outcome="crashed"), "unknown outcome 'crashed'"),
    (lambda d: replace(d, velocity_bound=d.velocity_bound * 2),
     "its velocity bounds differ from the store's"),
    (lambda d: replace(d, min_speed=float("nan")), "min_speed is not a finite number"),
    (lambda d: replace(d, steps={k: v for k, v in d.steps.items() if k != "headings_h"}),
     "has no array headings_h"),
    (lambda d: replace(d, steps={**d.steps, "goal_h": d.steps["goal_h"][:-1]}),
     "goal_h has shape"),
    (lambda d: replace(d, steps={**d.steps, "headings_h": d.steps["headings_h"][:, :4]}),
     "headings_h rows are (4, 3), the store's are (13, 3)"),
    (lambda d: replace(d, steps={**d.steps, "depth_mm": d.steps["depth_mm"].astype(int) - 1}),
     "depth_mm does not fit uint16"),
    (lambda d: replace(d, steps={**d.steps, "fallback": d.steps["fallback"].astype(str)}),
     "fallback is <U5, not numbers"),
])
def test_an_episode_the_store_cannot_take_is_refused_before_any_write(one, episodes, tamper,
                                                                     message):
    before = store_bytes(one)
    store = DemoStore(one, mode="r+")
    with pytest.raises(DatasetError, match=re.escape(message)):
        store.append(tamper(episodes[1]))
    assert store_bytes(one) == before


def test_an_episode_without_steps_is_refused(one, episodes):
    before = store_bytes(one)
    empty = replace(episodes[1], steps={k: v[:0] for k, v in episodes[1].steps.items()})
    with pytest.raises(ConfigError, match=r"one\.zarr: episode seed 1 has no steps; refused, "
                                          r"the store keeps its 1 committed"):
        DemoStore(one, mode="r+").append(empty)
    assert store_bytes(one) == before


# --- the same run, spelled differently ------------------------------------------------------

@pytest.mark.parametrize("spelling", ["./d.zarr", "d.zarr/", "absolute", "link.zarr", ".",
                                      "../here/d.zarr", "d.zarr/."])
def test_a_store_spelled_differently_is_the_same_run(one, tmp_path, replay, small_store,
                                                     monkeypatch, spelling):
    here = tmp_path / "here"
    here.mkdir()
    shutil.copytree(one, here / "d.zarr")
    (here / "link.zarr").symlink_to(here / "d.zarr")
    monkeypatch.chdir(here / "d.zarr" if spelling == "." else here)
    out = str(here / "d.zarr") if spelling == "absolute" else spelling
    assert main(collect_args(out, 1)) == 0  # already complete
    assert main(collect_args(out, 2)) == 0  # extended
    assert store_bytes(here / "d.zarr") == store_bytes(small_store)
    assert sorted(p.name for p in here.iterdir()) == ["d.log", "d.zarr", "link.zarr"]
    assert len((here / "d.log").read_text().splitlines()) == 1
    assert log_path(out) == here / "d.log"


def test_log_path_of_a_directory_without_a_name_is_one_error():
    with pytest.raises(ConfigError, match="names no store directory"):
        log_path("/")


def test_default_options_written_out_are_the_same_settings(two, replay, capsys):
    before = store_bytes(two)
    for extra in (["--planner-option", "obstacle_points=nearest"],
                  ["--vehicle-option", "max_speed=3", "--vehicle-option", "mode=rigid"]):
        assert main(collect_args(two, 2, *extra)) == 0
        assert "collected 0 episodes" in capsys.readouterr().out
    assert collect(config(two, episode=EpisodeConfig(goal_tolerance_m=0.5))).collected == 0
    assert store_bytes(two) == before
    err = cli_error(collect_args(two, 2, "--planner-option", "obstacle_points=all"), capsys)
    assert "other settings (planner_options)" in err
    err = cli_error(collect_args(two, 2, "--vehicle-option", "max_speed=2.5"), capsys)
    assert "other settings (episode)" in err
    assert store_bytes(two) == before


def test_settings_content_fills_defaults_and_leaves_unknown_names():
    plain = settings_content(config(Path("x")).fingerprint())
    assert plain["planner_options"]["obstacle_points"] == "nearest"
    assert plain["episode"]["goal_tolerance_m"] == 0.5
    assert plain["episode"]["vehicle"]["mode"] == "rigid"
    odd = {"planner": "nosuch", "planner_options": {"a": 1}, "platform": "boat"}
    assert settings_content(odd) == odd


# --- what a store can be on disk when collect meets it -------------------------------------

def test_an_out_that_is_a_file_is_refused(tmp_path, replay, capsys):
    out = tmp_path / "q.zarr"
    out.write_text("keep me")
    assert "is a file, not a store directory" in cli_error(collect_args(out), capsys)
    assert out.read_text() == "keep me" and replay["flown"] == []


def test_an_out_of_dot_in_a_directory_that_is_not_a_store(tmp_path, replay, monkeypatch,
                                                          capsys):
    (tmp_path / "notes.txt").write_text("keep me")
    monkeypatch.chdir(tmp_path)
    assert "exists and is not a pilot dataset" in cli_error(collect_args("."), capsys)
    assert (tmp_path / "notes.txt").read_text() == "keep me"


def test_an_uncommitted_tail_is_dropped_and_the_run_resumes(one, replay, small_store):
    store = DemoStore(one)
    E, T = store.committed.episodes, store.committed.steps
    for name, (dtype, _) in STEP_ARRAYS.items():  # a whole garbage episode, never committed
        array = zarr.open_array(one / "data" / name, mode="r+")
        array.resize((T + 40, *array.shape[1:]))
        array[T:] = np.nan if dtype.startswith("float") else 1
    for name in ("episode_ends", "episode_seed", "episode_outcome"):
        array = zarr.open_array(one / "meta" / name, mode="r+")
        array.resize((E + 1,))
        array[E] = 3
    (one / "data" / "depth_mm" / "c" / "0.deadbeef.partial").write_bytes(b"half")
    assert DemoStore(one).check() == []
    collect(config(one))
    assert store_bytes(one) == store_bytes(small_store)


@pytest.mark.parametrize("failing_write", [1, 7, 15, 16])
def test_a_write_that_fails_mid_episode_keeps_the_commit_and_resumes(one, replay, small_store,
                                                                     monkeypatch, capsys,
                                                                     failing_write):
    """A full disk (ENOSPC) at the n-th array write of episode 1 (15 step arrays, then the
    meta arrays): one line, episode 0 kept, and the same command resumes."""
    calls = []
    original = zarr.Array.__setitem__

    def setitem(self, selection, value):
        calls.append(self.path)
        if len(calls) == failing_write:
            raise OSError(28, "No space left on device", str(one / self.path))
        return original(self, selection, value)

    monkeypatch.setattr(zarr.Array, "__setitem__", setitem)
    err = cli_error(collect_args(one), capsys)
    assert "No space left on device" in err and str(one) in err
    monkeypatch.setattr(zarr.Array, "__setitem__", original)
    assert DemoStore(one).committed.episodes == 1 and DemoStore(one).check() == []
    assert main(collect_args(one)) == 0
    assert store_bytes(one) == store_bytes(small_store)


def test_a_store_with_nothing_committed_and_missing_arrays_is_started_afresh(
        tmp_path, replay, episodes, small_store):
    """What a run stopped inside DemoStore.create leaves: no episode to keep."""
    out = tmp_path / "q.zarr"
    DemoStore.create(out, config(out).fingerprint(), episodes[0])
    shutil.rmtree(out / "data" / "headings_h")
    shutil.rmtree(out / "meta")
    (out / "notes.txt").write_text("mine")
    with pytest.raises(DatasetError, match=r"holds no committed episode and other files "
                                           r"\(notes.txt\)"):
        collect(config(out))
    assert (out / "notes.txt").read_text() == "mine" and replay["flown"] == []
    (out / "notes.txt").unlink()
    collect(config(out))
    assert store_bytes(out) == store_bytes(small_store)


def test_a_read_only_store_is_refused_before_anything_is_flown(two, replay, monkeypatch,
                                                               capsys):
    if os.geteuid() == 0:  # root writes through permission bits: fail the probe instead
        def refuse(*args, **kwargs):
            raise PermissionError(13, "Permission denied")

        monkeypatch.setattr(store_module.tempfile, "TemporaryFile", refuse)
    before = store_bytes(two)
    modes = {p: p.stat().st_mode for p in [two, *two.rglob("*")]}
    for p in modes:
        p.chmod(p.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        assert main(collect_args(two, 2)) == 0  # complete: nothing to write, accepted
        assert "collected 0 episodes" in capsys.readouterr().out
        err = cli_error(collect_args(two, 3), capsys)
        assert f"{two}: the store is read-only" in err and "nothing was changed" in err
    finally:
        for p, mode in modes.items():
            p.chmod(mode)
    assert replay["flown"] == [] and store_bytes(two) == before


# --- pilot train on a broken store: one line, before any training ---------------------------

@pytest.mark.parametrize(("tamper", "message"), [
    ("meta", "array meta/episode_ends is missing"),
    ("ends", "meta/episode_ends is not strictly increasing"),
    ("nan", "array data/accel_cmd_h is not finite at step 9 (episode 0, its step 9)"),
    ("data", "array data/goal_h is missing"),
    ("bounds", "bounds.acceleration is not a list of finite numbers"),
])
def test_train_on_a_broken_store_is_one_line(two, tmp_path, capsys, tamper, message):
    if tamper == "meta":
        shutil.rmtree(two / "meta")
    elif tamper == "ends":
        ends = DemoStore(two).episode_ends()
        write(two, "episode_ends", slice(None), [ends[1] - 1, ends[1] - 1])
    elif tamper == "nan":
        write(two, "accel_cmd_h", (9, 3, 1), np.nan)
    elif tamper == "data":
        shutil.rmtree(two / "data" / "goal_h")
    else:
        doc = json.loads((two / "zarr.json").read_text())
        doc["attributes"]["bounds"]["acceleration"] = "fast"
        (two / "zarr.json").write_text(json.dumps(doc))
    yaml = tmp_path / "tiny.yaml"
    yaml.write_text("policy: {variant: pilot-h5, encoder_width: 4, tcn_channels: 16, "
                    "mlp_hidden: 32}\nepochs: 1\nbatch_size: 16\nwindow: 4\nthreads: 1\n")
    err = cli_error(["train", "--config", str(yaml), "--dataset", str(two), "--out",
                     str(tmp_path / "run"), "--no-progress"], capsys)
    assert str(two) in err and message in err
    assert not (tmp_path / "run" / "train_state.pt").exists()
