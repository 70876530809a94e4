import json
import subprocess
import sys

import numpy as np
import pytest
import torch
from PIL import Image

from pilot.cli import main
from pilot.data.schema import STEP_ARRAYS
from pilot.data.store import META_ARRAYS, DemoStore
from pilot.deploy import Runtime
from pilot.deploy.export import weights_sha256
from pilot.models import SHIPPED_ONNX
from pilot.policy.checkpoint import load_checkpoint
from pilot.sim import EpisodeLog
from pilot.vehicles import make_vehicle
from pilot.world import Arena, make_arena


def test_pilot_arena_writes_json_and_figures(tmp_path, capsys):
    assert main(["arena", "--platform", "quadrotor", "--name", "tilted", "--seed", "3",
                 "--out", str(tmp_path)]) == 0
    arena = Arena.load(tmp_path / "arena.json")
    assert arena.to_dict() == make_arena("quadrotor", "tilted", 3).to_dict()
    for name in ("top_view.png", "depth.png"):
        with Image.open(tmp_path / name) as image:
            assert image.size[0] > 400 and np.asarray(image).std() > 10  # not blank
    assert "24 obstacles" in capsys.readouterr().out


def test_unknown_arena_is_one_line_and_exit_2(tmp_path, capsys):
    assert main(["arena", "--name", "forest", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "choose one of: sparse, moderate" in err[0]
    assert not (tmp_path / "arena.json").exists()


def test_console_script_runs_as_a_module(tmp_path):
    out = subprocess.run([sys.executable, "-m", "pilot.cli", "arena", "--platform",
                          "fixedwing", "--name", "sparse", "--no-noise", "--out",
                          str(tmp_path)], capture_output=True, text=True, check=True)
    assert "fixedwing/sparse" in out.stdout
    assert json.loads((tmp_path / "arena.json").read_text())["platform"] == "fixedwing"


# --- the commands at toy scale, in process -------------------------------------------------
EVALUATE = ["evaluate", "--planner", "straight", "--arena", "sparse", "--trials", "2",
            "--seed", "7", "--planner-option", "speed_fraction=0.5", "--no-progress"]


def npz_state(out):
    """Each trial log's bytes and modification time."""
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns)
            for p in sorted((out / "trials").glob("*.npz"))}


def flown(out, seed):
    """What a trial log records apart from compute times."""
    log = EpisodeLog.load_npz(out / "trials" / f"{seed}.npz")
    return log.outcome, [getattr(log, name).tolist() for name in (
        "t", "position", "velocity", "acceleration_cmd", "yaw", "clearance", "plan_index")]


@pytest.mark.slow
def test_evaluate_then_resume_then_refuse_then_overwrite(tmp_path, capsys):
    out = tmp_path / "ev"
    assert main([*EVALUATE, "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "straight on quadrotor/sparse: SR" in printed and "over 2 trials" in printed
    assert f"wrote {out}" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["planner"], summary["trials"], summary["seed"]) == ("straight", 2, 7)
    assert sum(summary["outcomes"].values()) == 2
    lines = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert [line["seed"] for line in lines] == [7, 8]
    # the option string reached the planner as a number, and it flew at half speed
    assert json.loads((out / "config.json").read_text())["planner_options"] == {
        "speed_fraction": 0.5}
    limit = make_vehicle("quadrotor").max_speed
    for seed in (7, 8):
        log = EpisodeLog.load_npz(out / "trials" / f"{seed}.npz")
        assert 0.3 * limit < np.linalg.norm(log.velocity, axis=1).max() < 0.6 * limit
    before = npz_state(out)

    # --resume on a finished run flies nothing again and reports the same
    assert main([*EVALUATE, "--out", str(out), "--resume"]) == 0
    assert npz_state(out) == before
    assert json.loads((out / "summary.json").read_text()) == summary
    capsys.readouterr()

    # the same command without --resume or --overwrite is refused, nothing touched
    assert main([*EVALUATE, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "already holds results" in err[0] and "--overwrite" in err[0]
    assert npz_state(out) == before

    # --overwrite flies again: the same (seeded) trials, but for the compute times
    first = {seed: flown(out, seed) for seed in (7, 8)}
    assert main([*EVALUATE, "--out", str(out), "--overwrite"]) == 0
    after = npz_state(out)
    assert all(after[k][1] != before[k][1] for k in after)  # rewritten
    assert {seed: flown(out, seed) for seed in (7, 8)} == first
    again = json.loads((out / "summary.json").read_text())
    assert {**again, "ct_ms": None} == {**summary, "ct_ms": None}


@pytest.mark.slow
def test_collect_resumes_to_the_same_store_and_dataset_reads_it(tmp_path, small_store,
                                                                capsys):
    """1 episode, then the same command asking for 2 resumes: the store equals the one the
    API collected with the same settings (the session's small_store)."""
    store = tmp_path / "q.zarr"
    collect = ["collect", "--episodes", "1", "--out", str(store), "--no-progress"]
    assert main(collect) == 0
    assert "collected 1 episodes" in capsys.readouterr().out
    collect[2] = "2"
    assert main(collect) == 0
    printed = capsys.readouterr().out
    assert "collected 1 episodes" in printed and "2 episodes" in printed
    assert main(collect) == 0  # nothing left to do
    assert "collected 0 episodes" in capsys.readouterr().out

    ours, theirs = DemoStore(store), DemoStore(small_store)
    assert ours.committed == theirs.committed
    for name in (*META_ARRAYS, *STEP_ARRAYS):
        np.testing.assert_array_equal(ours.read(name), theirs.read(name), err_msg=name)

    assert main(["dataset", "info", str(store)]) == 0
    info = capsys.readouterr().out
    steps = ours.committed.steps
    assert f"{store}: quadrotor/train, 2 episodes, {steps} steps" in info
    assert main(["dataset", "check", str(store)]) == 0
    assert f"{store}: ok (2 episodes, {steps} steps, every chunk read)" in \
        capsys.readouterr().out


TINY_YAML = """\
dataset: nowhere.zarr
out: nowhere
policy: {variant: pilot-h5, encoder_width: 4, tcn_channels: 16, mlp_hidden: 32}
epochs: 5
batch_size: 16
window: 4
validation_fraction: 0.5
threads: 1
"""


def test_train_one_epoch_then_export_and_run_the_onnx(small_store, tmp_path, capsys,
                                                      monkeypatch):
    monkeypatch.chdir(tmp_path)  # the YAML's own dataset and out would land here
    config = tmp_path / "tiny.yaml"
    config.write_text(TINY_YAML)
    run = tmp_path / "run"
    assert main(["train", "--config", str(config), "--dataset", str(small_store), "--out",
                 str(run), "--epochs", "1", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    checkpoint = run / "model.safetensors"
    assert "trained 1 epochs" in printed and "val_imitation" in printed
    assert f"wrote {checkpoint}" in printed
    assert not (tmp_path / "nowhere").exists()  # the overrides won
    model, info = load_checkpoint(checkpoint)
    assert info["epochs"] == 1
    assert (model.config.variant, model.config.encoder_width) == ("pilot-h5", 4)
    assert len((run / "history.jsonl").read_text().splitlines()) == 1

    onnx = tmp_path / "m.onnx"
    assert main(["export", "--checkpoint", str(checkpoint), "--out", str(onnx)]) == 0
    printed = capsys.readouterr().out
    assert f"wrote {onnx} (pilot-h5, depth (64, 112), weights sha256 " \
           f"{weights_sha256(model)[:12]}" in printed
    runtime = Runtime(onnx)
    assert runtime.config == model.config.to_dict()
    assert runtime.weights_sha256 == weights_sha256(model)
    # the export computes what the trained model computes (first step: padded window)
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 7.0, size=(64, 112)).astype(np.float32)
    velocity, goal = np.array([1.0, 0.2, -0.1]), np.array([8.0, -1.0, 0.5])
    k = model.config.history
    with torch.no_grad():
        eager = model(torch.from_numpy(np.stack([depth] * k))[None],
                      torch.tensor(np.stack([velocity] * k), dtype=torch.float32)[None],
                      torch.tensor(goal, dtype=torch.float32)[None])[0].numpy()
    np.testing.assert_allclose(runtime.step(depth, velocity, goal), eager, atol=1e-4)


def test_export_without_a_checkpoint_reproduces_the_shipped_onnx(tmp_path, capsys):
    onnx = tmp_path / "shipped.onnx"
    assert main(["export", "--out", str(onnx)]) == 0
    assert "(pilot, depth (64, 112)" in capsys.readouterr().out
    ours, shipped = Runtime(onnx), Runtime(SHIPPED_ONNX)
    assert ours.weights_sha256 == shipped.weights_sha256 and ours.config == shipped.config
    rng = np.random.default_rng(1)
    for _ in range(3):  # a few streaming steps: the feature buffers agree too
        depth = rng.uniform(0.5, 7.0, size=(64, 112)).astype(np.float32)
        velocity, goal = rng.normal(size=3), rng.normal(size=3) * 5
        np.testing.assert_allclose(ours.step(depth, velocity, goal),
                                   shipped.step(depth, velocity, goal), atol=1e-5)


@pytest.mark.slow
def test_demo_flies_the_shipped_student_by_default(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["demo", "--out", str(out), "--trials", "1", "--arena", "sparse", "--seed",
                 "3", "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert "| expert |" in printed and "| pilot |" in printed
    assert f"wrote {out / 'demo.png'} and {out / 'summary.json'}" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert (summary["checkpoint"], summary["trials"], summary["seed"], summary["arena"]) == (
        "shipped", 1, 3, "sparse")
    assert set(summary["planners"]) == {"expert", "pilot"}
    for planner, entry in summary["planners"].items():
        # each planner's own evaluation directory holds the numbers the demo reports
        assert json.loads((out / planner / "summary.json").read_text()) == entry
        assert entry["trials"] == 1 and entry["planner"] == planner
    assert summary["table"].splitlines()[0] in printed
    with Image.open(out / "demo.png") as image:
        assert image.size[0] > 800 and np.asarray(image).std() > 10  # a figure, not blank
