"""One guard for a store, shared by every command that consumes one: a store whose data
disagree with its normalisation statistics (a velocity of 1e30, the sums left as they were)
is refused alike by ``pilot dataset check``, ``pilot collect`` (extending it), the training
loader and ``pilot train`` — with one line, before anything is written."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import zarr

from pilot.cli import main
from pilot.data import DatasetError
from pilot.data.dataset import DemoDataset


@pytest.fixture
def tampered(small_store, tmp_path) -> Path:
    out = tmp_path / "q.zarr"
    shutil.copytree(small_store, out)
    zarr.open_array(out / "data" / "velocity_h", mode="r+")[3, 0] = 1e30
    return out


def _one_line(argv: list[str], capsys) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("pilot: error: "), err
    return err


MISMATCH = "stats_sums.velocity_h does not match data/velocity_h"


def test_the_check_and_the_loader_refuse_it_alike(tampered, capsys):
    assert MISMATCH in _one_line(["dataset", "check", str(tampered)], capsys)
    with pytest.raises(DatasetError, match=MISMATCH):
        DemoDataset(tampered, history=2)


def test_train_refuses_it_before_writing_its_run(tampered, tmp_path, capsys):
    config = tmp_path / "train.yaml"
    config.write_text(f"dataset: {tampered}\nout: {tmp_path / 'run'}\nepochs: 1\n"
                      f"batch_size: 8\nwindow: 2\npolicy: {{history: 2}}\n")
    assert MISMATCH in _one_line(["train", "--config", str(config), "--no-progress"], capsys)
    assert not (tmp_path / "run").exists()


def test_collect_will_not_extend_it(tampered, capsys):
    before = sorted(p.stat().st_mtime_ns for p in tampered.rglob("*") if p.is_file())
    err = _one_line(["collect", "--out", str(tampered), "--episodes", "3", "--arena", "sparse",
                     "--no-progress", "--vehicle-option", "mode=point_mass"], capsys)
    assert MISMATCH in err or "other settings" in err
    assert sorted(p.stat().st_mtime_ns for p in tampered.rglob("*") if p.is_file()) == before


@pytest.mark.parametrize(("change", "needle"), [
    ({"platform": "boat"}, "platform 'boat' is not one of quadrotor, fixedwing"),
    ({"slots": -1}, "field 'slots'=-1 is outside"),
    ({"perturb_mps": 1e300}, "field 'perturb_mps'"),
    ({"episode": {"vehicle": [1, 2]}}, "field 'episode.vehicle' must be a mapping"),
])
def test_a_collection_config_out_of_its_schema_is_refused(small_store, tmp_path, capsys,
                                                          change, needle):
    import json

    out = tmp_path / "q.zarr"
    shutil.copytree(small_store, out)
    doc = json.loads((out / "zarr.json").read_text())
    doc["attributes"]["config"].update(change)
    (out / "zarr.json").write_text(json.dumps(doc))
    assert needle in _one_line(["dataset", "check", str(out)], capsys)
    with pytest.raises(DatasetError, match="attribute config"):
        DemoDataset(out, history=2)
