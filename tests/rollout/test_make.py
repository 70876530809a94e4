"""pilot make on a toy recipe: from nothing, a rerun that does nothing, an interrupted make
that resumes, a finished stage whose settings changed refused."""

from __future__ import annotations

import hashlib
import json

import pytest

import pilot.rollout.ship as ship_module
from pilot.cli import main
from pilot.deploy import Runtime

TINY = """\
name: tiny
platform: quadrotor
planner: pilot
stem: tiny-quadrotor
protocol: "a toy: 2 expert episodes, 1 epoch of a tiny student, 1 DAgger round"
collect:
  - {episodes: 2, seed: 0, out: data/q.zarr}
train:
  dataset: data/q.zarr
  out: runs/tiny
  policy: {variant: pilot, encoder_width: 4, tcn_channels: 16, mlp_hidden: 32}
  epochs: 1
  batch_size: 16
  window: 4
  validation_fraction: 0.5
  threads: 1
"""
DAGGER = """\
dagger: {out: runs/dagger, rounds: 1, episodes: 2, epochs: 1, eval_episodes: 0}
ship_round: 1
"""


def _sha(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.fixture
def recipe(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(TINY)
    return path


@pytest.mark.slow
def test_make_from_nothing_then_a_rerun_does_nothing(tmp_path, capsys):
    path = tmp_path / "tiny-dagger.yaml"
    path.write_text(TINY + DAGGER)
    root = tmp_path / "made"
    assert main(["make", str(path), "--out", str(root), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "[4/4] ship done" in printed and f"made tiny in {root}" in printed
    model, onnx = root / "tiny-quadrotor.safetensors", root / "tiny-quadrotor.onnx"
    # the shipped checkpoint is DAgger round 1's, byte for byte; the ONNX reads it
    assert _sha(model) == _sha(root / "runs" / "dagger" / "round-1" / "model.safetensors")
    assert Runtime(onnx).config["variant"] == "pilot"
    provenance = json.loads((root / "tiny-quadrotor.json").read_text())
    assert provenance["commands"] == ["pilot make tiny"] and provenance["sha256"] == _sha(model)
    assert [s["stage"] for s in provenance["stages"]] == ["collect-0", "train", "dagger", "ship"]
    assert all(s["done"] and s["wall_s"] > 0 for s in provenance["stages"])
    assert provenance["dataset"][0]["episodes"] == 2
    assert provenance["recipe"]["dagger"]["rounds"] == 1
    # a training record with relative paths, as the shipped ones (the root is the cwd)
    run = json.loads((root / "runs" / "dagger" / "round-1" / "config.json").read_text())
    assert run["train"]["dataset"] == ["data/q.zarr", "runs/dagger/dagger.zarr"]

    before = {p: p.stat().st_mtime_ns for p in root.glob("*.*")}
    assert main(["make", str(path), "--out", str(root), "--no-progress"]) == 0
    assert capsys.readouterr().out.count("done before") == 4
    assert {p: p.stat().st_mtime_ns for p in root.glob("*.*")} == before


@pytest.mark.slow
def test_an_interrupted_make_resumes_where_it_stopped(recipe, tmp_path, monkeypatch, capsys):
    root = tmp_path / "made"
    real = ship_module.ship

    def interrupted(_recipe):
        raise KeyboardInterrupt

    monkeypatch.setattr(ship_module, "ship", interrupted)
    assert main(["make", str(recipe), "--out", str(root), "--no-progress"]) == 130
    assert "re-run with --resume" in capsys.readouterr().err
    state = json.loads((root / "make.json").read_text())["stages"]
    assert [state[s]["done"] for s in ("collect-0", "train", "ship")] == [True, True, False]
    monkeypatch.setattr(ship_module, "ship", real)
    assert main(["make", str(recipe), "--out", str(root), "--no-progress"]) == 2
    assert "pass --resume" in capsys.readouterr().err
    assert main(["make", str(recipe), "--out", str(root), "--resume", "--no-progress"]) == 0
    after = json.loads((root / "make.json").read_text())["stages"]
    assert after["train"] == {**state["train"], "ran": False}  # not trained again
    assert after["ship"]["done"] and (root / "tiny-quadrotor.onnx").exists()
    # a finished stage made with other settings is refused, naming them
    assert main(["make", str(recipe), "--out", str(root), "--set", "train.seed=3"]) == 2
    assert "stage train finished with other settings (seed)" in capsys.readouterr().err


def test_make_refuses_a_root_that_holds_something_else(recipe, tmp_path, capsys):
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "file").write_text("x")
    assert main(["make", str(recipe), "--out", str(tmp_path / "other")]) == 2
    assert "holds no make" in capsys.readouterr().err
    assert main(["make", str(recipe), "--set", "collect.0.episodes=zero"]) == 2
    assert "--set collect.0.episodes wants an integer" in capsys.readouterr().err
