"""Every way a store can be broken on disk is one DatasetError line naming the store and what
is wrong — from ``DemoStore.check`` (``pilot dataset check``), from every read, and from the
training loader — never a KeyError, an IndexError or silent garbage.

Each test tampers with a copy of the session's 2-episode ``small_store``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import zarr

from pilot.cli import main
from pilot.data import DatasetError, DemoStore
from pilot.data.dataset import DemoDataset, WindowDataset
from pilot.data.schema import OUTCOMES, STEP_ARRAYS, STEP_ROWS
from pilot.data.store import _codecs


@pytest.fixture
def store(small_store, tmp_path) -> Path:
    """A private copy of the 2-episode store."""
    out = tmp_path / "q.zarr"
    shutil.copytree(small_store, out)
    return out


def key(name: str) -> str:
    return f"meta/{name}" if name in ("episode_ends", "episode_seed", "episode_outcome") \
        else f"data/{name}"


def write(path: Path, name: str, index, value) -> None:
    """Write ``value`` at ``index`` of one array (a valid, checksummed chunk)."""
    array = zarr.open_array(path / key(name), mode="r+")
    array[index] = value


def recreate(path: Path, name: str, values: np.ndarray) -> None:
    """Replace an array by ``values`` (their dtype and shape), as a foreign writer might."""
    group = zarr.open_group(path, mode="r+")
    del group[key(name)]
    group.create_array(key(name), data=values, chunks=(4096, *values.shape[1:]),
                       compressors=_codecs())


def attributes(path: Path, **changes) -> None:
    """Change (None: remove) group attributes in zarr.json."""
    doc = json.loads((path / "zarr.json").read_text())
    for name, value in changes.items():
        if value is None:
            doc["attributes"].pop(name, None)
        else:
            doc["attributes"][name] = value
    (path / "zarr.json").write_text(json.dumps(doc))


def attrs(path: Path) -> dict:
    return json.loads((path / "zarr.json").read_text())["attributes"]


def first_problem(path: Path) -> str:
    problems = DemoStore(path).check()
    assert problems, "the check found nothing"
    return problems[0]


def check_cli(path: Path, capsys) -> str:
    """``pilot dataset check`` on ``path``: exit 2 and one stderr line, returned."""
    assert main(["dataset", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"pilot: error: {path}"), err
    return err[0]


def loader_error(path: Path) -> str:
    """The one-line error of both training datasets on ``path``."""
    with pytest.raises(DatasetError) as window:
        WindowDataset(path, history=2, window=4)
    with pytest.raises(DatasetError) as steps:
        DemoDataset(path, history=2)
    assert str(window.value) == str(steps.value)
    message = str(window.value)
    assert "\n" not in message and message.startswith(str(path))
    return message


def ends(path: Path) -> np.ndarray:
    return DemoStore(path).episode_ends()


# --- the cases of the issue ----------------------------------------------------------------

def test_the_small_store_is_sound_in_both_checks(store):
    assert DemoStore(store).check() == [] and DemoStore(store).check(full=False) == []


def test_a_nan_in_a_step_array_is_named_with_its_step_and_episode(store, capsys):
    e0 = int(ends(store)[0])
    write(store, "velocity_h", (e0 + 3, 1), np.nan)
    problem = first_problem(store)
    assert f"data/velocity_h is not finite at step {e0 + 3} (episode 1, its step 3)" in problem
    assert "data/velocity_h is not finite" in check_cli(store, capsys)
    assert "data/velocity_h is not finite" in loader_error(store)
    with pytest.raises(DatasetError, match=r"q\.zarr: array data/velocity_h is not finite"):
        DemoStore(store).read("velocity_h")


@pytest.mark.parametrize("name", [n for n, (d, _) in STEP_ARRAYS.items() if d.startswith("float")])
def test_every_floating_point_array_is_checked_finite(store, name):
    index = (5,) + (0,) * len(STEP_ROWS[name])
    write(store, name, index, np.inf)
    assert any(f"data/{name} is not finite at step 5 (episode 0, its step 5) (inf)" in p
               for p in DemoStore(store).check())
    with pytest.raises(DatasetError, match=f"data/{name} is not finite at step 5"):
        DemoStore(store).read(name)


def test_non_increasing_episode_ends_are_refused_by_check_and_loader(store, capsys):
    T = DemoStore(store).committed.steps
    write(store, "episode_ends", slice(None), [T, T])
    assert "meta/episode_ends is not strictly increasing: episode 1 ends at step" in \
        first_problem(store)
    assert "not strictly increasing" in check_cli(store, capsys)
    assert "meta/episode_ends is not strictly increasing" in loader_error(store)


def test_episode_ends_starting_at_zero_is_a_zero_length_episode(store):
    T = DemoStore(store).committed.steps
    write(store, "episode_ends", slice(None), [0, T])
    assert "episode 0 ends at step 0" in first_problem(store)
    assert "episode 0 ends at step 0" in loader_error(store)


def test_episode_ends_must_end_at_the_committed_step_count(store):
    T = DemoStore(store).committed.steps
    write(store, "episode_ends", 1, T - 1)
    assert f"the last episode ends at step {T - 1}, the commit record holds {T}" in \
        first_problem(store)
    assert "the last episode ends" in loader_error(store)


def test_a_meta_array_shorter_than_the_commit_record(store):
    zarr.open_array(store / "meta" / "episode_seed", mode="r+").resize((1,))
    assert first_problem(store) == "array meta/episode_seed has 1 rows, the commit record needs 2"
    assert "meta/episode_seed has 1 rows" in loader_error(store)


def test_an_outcome_that_indexes_no_outcome(store):
    write(store, "episode_outcome", 1, len(OUTCOMES))
    assert first_problem(store).startswith(f"meta/episode_outcome of episode 1 is {len(OUTCOMES)}")
    assert "meta/episode_outcome" in loader_error(store)


def test_non_finite_bounds_are_refused(store, capsys):
    bounds = attrs(store)["bounds"]
    bounds["velocity"][0] = float("nan")  # json writes NaN, Python reads it back
    attributes(store, bounds=bounds)
    assert first_problem(store).startswith("zarr.json attribute bounds.velocity is not a list "
                                           "of finite numbers")
    assert "bounds.velocity" in check_cli(store, capsys)
    assert "bounds.velocity" in loader_error(store)


def test_non_finite_normalisation_sums_are_refused(store):
    sums = attrs(store)["stats_sums"]
    sums["goal_h"]["sumsq"][2] = float("inf")
    attributes(store, stats_sums=sums)
    assert "stats_sums.goal_h" in first_problem(store)
    with pytest.raises(DatasetError, match=r"stats_sums\.goal_h"):
        DemoStore(store).stats()


def test_meta_removed_is_one_line_in_check_and_loader(store, capsys):
    shutil.rmtree(store / "meta")
    assert first_problem(store) == "array meta/episode_ends is missing"
    assert "array meta/episode_ends is missing" in check_cli(store, capsys)
    assert "array meta/episode_ends is missing" in loader_error(store)
    assert main(["dataset", "info", str(store)]) == 2
    assert "meta/episode_outcome is missing" in capsys.readouterr().err


@pytest.mark.parametrize("name", ["depth_mm", "control_points_h", "fallback"])
def test_a_missing_step_array_is_named(store, name):
    shutil.rmtree(store / "data" / name)
    assert f"array data/{name} is missing" in DemoStore(store).check()
    assert f"array data/{name} is missing" in loader_error(store)


# --- adversarial cases ---------------------------------------------------------------------

def test_a_group_zarr_json_of_another_format(store, capsys):
    attributes(store, format="pilot-policy")
    assert "not a pilot dataset (format 'pilot-policy'" in check_cli(store, capsys)
    assert "not a pilot dataset" in loader_error(store)


def test_a_newer_schema_version_is_refused(store, capsys):
    attributes(store, schema_version=2)
    assert "schema version 2; this pilot reads version 1" in check_cli(store, capsys)


def test_a_truncated_group_zarr_json(store, capsys):
    text = (store / "zarr.json").read_text()
    (store / "zarr.json").write_text(text[: len(text) // 2])
    assert "not a readable zarr store" in check_cli(store, capsys)
    assert "not a readable zarr store" in loader_error(store)


def test_a_zarr_json_that_is_not_a_group(store, capsys):
    shutil.copy(store / "data" / "time_s" / "zarr.json", store / "zarr.json")
    assert "not a readable zarr store" in check_cli(store, capsys)


@pytest.mark.parametrize("record", [None, {"episodes": 2}, {"episodes": -1, "steps": 3},
                                    {"episodes": "2", "steps": 169}, {"episodes": 3, "steps": 2},
                                    {"episodes": 0, "steps": 5}, [2, 169]])
def test_a_malformed_commit_record(store, capsys, record):
    attributes(store, committed=record)
    assert "the commit record (zarr.json attribute 'committed') is malformed" in \
        check_cli(store, capsys)
    assert "commit record" in loader_error(store)


def test_a_commit_record_beyond_the_arrays(store):
    T = DemoStore(store).committed.steps
    attributes(store, committed={"episodes": 2, "steps": T + 10})
    problems = DemoStore(store).check()
    assert f"array data/time_s has {T} rows, the commit record needs {T + 10}" in problems
    with pytest.raises(DatasetError, match=rf"data/depth_mm has {T} rows, the commit record"):
        DemoStore(store).read("depth_mm")
    assert "the commit record needs" in loader_error(store)


def test_a_truncated_array_zarr_json(store, capsys):
    meta = store / "data" / "goal_h" / "zarr.json"
    meta.write_text(meta.read_text()[:40])
    assert "array data/goal_h is unreadable" in check_cli(store, capsys)
    assert "array data/goal_h is unreadable" in loader_error(store)


@pytest.mark.parametrize(("name", "dtype"), [("time_s", "float64"), ("fallback", "uint8"),
                                             ("depth_mm", "float32"),
                                             ("episode_ends", "float64")])
def test_an_array_of_the_wrong_dtype(store, name, dtype):
    values = DemoStore(store).read(name).astype(dtype)
    recreate(store, name, values)
    expected = dict(STEP_ARRAYS)[name][0] if name in STEP_ARRAYS else "int64"
    assert f"array {key(name)} is {dtype}; a pilot dataset stores it as {expected}" in \
        DemoStore(store).check()
    assert f"{key(name)} is {dtype}" in loader_error(store)


def test_an_array_with_another_number_of_axes(store):
    values = DemoStore(store).read("velocity_h")
    recreate(store, "velocity_h", values[:, :, None])
    assert "array data/velocity_h has shape" in first_problem(store)
    assert "with 2 axes" in loader_error(store)


def test_an_array_with_rows_of_the_wrong_fixed_size(store):
    values = DemoStore(store).read("goal_h")
    recreate(store, "goal_h", np.concatenate([values, values[:, :1]], axis=1))
    assert first_problem(store) == "array data/goal_h has rows (4,), a pilot dataset has (3,)"
    assert "data/goal_h has rows (4,)" in loader_error(store)


def test_rows_that_disagree_with_the_config(store):
    depth = DemoStore(store).read("depth_mm")
    recreate(store, "depth_mm", depth[:, ::2])
    assert first_problem(store) == ("array data/depth_mm has rows (32, 112): h = 32, the "
                                    "config's episode.depth_height has h = 64")
    assert "h = 32" in loader_error(store)


def test_rows_that_disagree_with_another_array(store):
    headings = DemoStore(store).read("headings_h")
    recreate(store, "headings_h", headings[..., :2])
    assert first_problem(store) == ("array data/headings_h has rows (13, 2): n = 2, "
                                    "data/control_points_h has n = 3")


def test_bounds_with_another_facet_count_than_the_arrays(store):
    bounds = attrs(store)["bounds"]
    bounds["velocity"], bounds["acceleration"] = bounds["velocity"][:4], bounds["acceleration"][:4]
    attributes(store, bounds=bounds)
    assert "array data/velocity_normals_h has rows (10, 3): F = 10, bounds.velocity has F = 4" \
        in DemoStore(store).check()


def test_a_chunk_replaced_by_another_arrays_chunk_of_the_same_size(store, capsys):
    """CRC-32C guards a chunk's bytes, not its place: a chunk moved from another array
    decodes. The content checks catch it: the seeds are not seed + episode; velocity_h's
    values no longer match its normalisation sums."""
    shutil.copy(store / "meta/episode_ends/c/0", store / "meta/episode_seed/c/0")
    assert "meta/episode_seed of episode 0 is" in check_cli(store, capsys)
    velocity = next(p for p in (store / "data/velocity_h/c").rglob("*") if p.is_file())
    goal = store / "data/goal_h" / velocity.relative_to(store / "data/velocity_h")
    shutil.copy(goal, velocity)
    assert any(p.startswith("zarr.json attribute stats_sums.velocity_h does not match "
                            "data/velocity_h") for p in DemoStore(store).check())


def test_a_chunk_replaced_by_a_chunk_of_another_shape(store, capsys):
    time_chunk = store / "data/time_s/c/0"
    shutil.copy(store / "meta/episode_ends/c/0", time_chunk)
    assert "chunk data/time_s/c/0 is corrupt" in check_cli(store, capsys)
    assert "chunk data/time_s/c/0 is corrupt" in loader_error(store)


def test_time_that_does_not_restart_with_an_episode(store):
    e0 = int(ends(store)[0])
    write(store, "time_s", e0, 0.05)
    assert first_problem(store) == (f"array data/time_s does not restart at 0 with its episode "
                                    f"at step {e0} (episode 1, its step 0): 0.05")
    write(store, "time_s", e0, 0.0)
    write(store, "time_s", 4, 0.0)
    assert "array data/time_s does not rise (after 0.3" in first_problem(store)


def test_a_finite_value_changed_under_the_normalisation_sums(store):
    write(store, "accel_cmd_h", (7, 0, 0), 1e3)
    assert DemoStore(store).check(full=False) == []  # the cheap part does not read it
    assert first_problem(store).startswith("zarr.json attribute stats_sums.accel_cmd_h does "
                                           "not match data/accel_cmd_h")


def test_normalisation_counts_against_the_commit_record(store):
    sums = attrs(store)["stats_sums"]
    sums["velocity_h"]["count"] += 1
    attributes(store, stats_sums=sums)
    assert "zarr.json attribute stats_sums.velocity_h counts" in \
        DemoStore(store).check(full=False)[0]


def test_seeds_that_are_not_seed_plus_episode(store):
    write(store, "episode_seed", 1, 7)
    assert first_problem(store) == ("meta/episode_seed of episode 1 is 7, the config's seed 0 "
                                    "+ 1 is 1")


def test_a_missing_config_attribute(store, capsys):
    attributes(store, config=None)
    assert "zarr.json holds no collection config" in check_cli(store, capsys)
    assert main(["dataset", "info", str(store)]) == 2
    assert "no collection config" in capsys.readouterr().err


def test_a_missing_chunk_is_found_by_the_cheap_check_too(store):
    (store / "meta/episode_outcome/c/0").unlink()
    assert DemoStore(store).check(full=False) == ["chunk meta/episode_outcome/c/0 is missing"]


def test_a_store_path_that_does_not_exist(tmp_path, capsys):
    path = tmp_path / "missing.zarr"
    assert check_cli(path, capsys).endswith("no such dataset (make one with pilot collect)")
    assert "no such dataset" in loader_error(path)
    assert not path.exists()


def test_a_store_path_that_is_a_file(tmp_path, capsys):
    path = tmp_path / "q.zarr"
    path.write_text("not a store")
    assert "not a pilot dataset (a file, not a store directory)" in check_cli(path, capsys)
    assert "a file" in loader_error(path)
    assert path.read_text() == "not a store"


def test_a_zarr_json_that_is_a_directory(store, capsys):
    (store / "zarr.json").unlink()
    (store / "zarr.json").mkdir()
    assert "not a pilot dataset (no zarr.json)" in check_cli(store, capsys)


def test_what_lies_beyond_the_commit_record_is_invisible(store):
    """An interrupted writer's tail — here NaN garbage, a whole extra episode — is not
    committed: check, reads and the loader see the committed episodes only."""
    before = DemoStore(store)
    E, T = before.committed.episodes, before.committed.steps
    for name in STEP_ARRAYS:
        array = zarr.open_array(store / key(name), mode="r+")
        array.resize((T + 50, *array.shape[1:]))
        if STEP_ARRAYS[name][0].startswith("float"):
            array[T:] = np.nan
    for name in ("episode_ends", "episode_seed", "episode_outcome"):
        array = zarr.open_array(store / key(name), mode="r+")
        array.resize((E + 1,))
        array[E] = 200  # neither an end, a seed nor an outcome
    (store / "data/time_s/c/0.abc.partial").write_bytes(b"half a chunk")
    after = DemoStore(store)
    assert after.check() == [] and after.committed == before.committed
    assert len(DemoDataset(store, history=2, skip_fallbacks=False)) == T


def test_the_loader_names_a_corrupt_chunk_of_an_array_it_reads(store):
    chunk = next(p for p in (store / "data/halfspace_offsets_h/c").rglob("*") if p.is_file())
    data = bytearray(chunk.read_bytes())
    data[len(data) // 2] ^= 0xFF  # one flipped byte: the checksum fails
    chunk.write_bytes(bytes(data))
    assert "data/halfspace_offsets_h/c/0/0/0 is corrupt" in loader_error(store)


def test_a_dataset_asking_for_a_negative_episode_names_it(store):
    with pytest.raises(ValueError, match="has 2 episodes; asked for -1"):
        DemoDataset(store, episodes=[0, -1])


def test_a_broken_group_metadata_under_the_store_is_reported(store, capsys):
    """zarr reads data/<name> without data/zarr.json; the check still names the damage."""
    (store / "data" / "zarr.json").write_text('{"zarr_format": 3, "node_')
    assert first_problem(store) == "data/zarr.json is missing or not a zarr group's metadata"
    assert "data/zarr.json is missing or not" in check_cli(store, capsys)
    (store / "meta" / "zarr.json").unlink()
    assert DemoStore(store).check()[1] == ("meta/zarr.json is missing or not a zarr group's "
                                           "metadata")


@pytest.mark.slow
def test_every_file_of_the_store_damaged_is_one_error_everywhere(small_store, tmp_path):
    """Each file of the store in turn deleted, cut in half or overwritten (in rotation): the
    check reports it (or the store will not open), the loader and a resume refuse it with
    one DatasetError line, and the resume changes nothing."""
    from pilot.rollout.collect import settings_content

    files = sorted(p.relative_to(small_store) for p in small_store.rglob("*") if p.is_file())
    assert len(files) > 30
    config = DemoStore(small_store).config
    for i, name in enumerate(files):
        path = tmp_path / f"{i}.zarr"
        shutil.copytree(small_store, path)
        target = path / name
        if i % 3 == 0:
            target.unlink()
        elif i % 3 == 1:
            target.write_bytes(target.read_bytes()[: target.stat().st_size // 2])
        else:
            target.write_bytes(b"\x00\xffnot zarr" * 8)
        before = {str(p): p.read_bytes() for p in path.rglob("*") if p.is_file()}
        try:
            assert DemoStore(path).check(), name
        except DatasetError as err:
            assert "\n" not in str(err)
        with pytest.raises(DatasetError):
            DemoDataset(path, history=2)
        with pytest.raises(DatasetError):
            DemoStore.resume(path, config, episodes=3, content=settings_content)
        assert {str(p): p.read_bytes() for p in path.rglob("*") if p.is_file()} == before
        shutil.rmtree(path)


def test_step_rows_agree_with_the_schema_descriptions():
    assert set(STEP_ROWS) == set(STEP_ARRAYS)
    for name, (_, doc) in STEP_ARRAYS.items():
        axes = doc[1:doc.index("]")].split(", ")
        assert axes[0] == "T" and len(axes) == 1 + len(STEP_ROWS[name]), name
        for axis, symbol in zip(axes[1:], STEP_ROWS[name], strict=True):
            assert str(symbol) == axis or (symbol, axis) == ("Ha", "H"), (name, axis, symbol)
