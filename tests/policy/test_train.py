"""Toy-scale end to end: 2 expert episodes → a few training steps → resume → 1 flight."""

from __future__ import annotations

import json

import pytest
import torch

from pilot.cli import main
from pilot.policy.checkpoint import load_checkpoint
from pilot.policy.config import TrainConfig
from pilot.policy.train import split_episodes, train

TINY = {"variant": "pilot-h5", "encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


def config(store, out, epochs, **kw) -> TrainConfig:
    return TrainConfig(dataset=str(store), out=str(out), policy=TINY, epochs=epochs,
                       batch_size=16, window=4, validation_fraction=0.5, threads=1, **kw)


def test_resume_continues_to_the_same_weights(small_store, tmp_path):
    whole = train(config(small_store, tmp_path / "whole", 2), progress=False)
    train(config(small_store, tmp_path / "split", 1), progress=False)
    resumed = train(config(small_store, tmp_path / "split", 2), resume=True, progress=False)
    # a run killed after its first epoch, resumed
    assert resumed is not None
    a, _ = load_checkpoint(whole.checkpoint)
    b, info = load_checkpoint(resumed.checkpoint)
    for (name, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items(), strict=True):
        assert torch.equal(x, y), name
    assert info["epochs"] == 2
    rows = [json.loads(line) for line in (tmp_path / "split" / "history.jsonl").open()]
    assert [r["epoch"] for r in rows] == [1, 2]
    assert {"train_imitation", "train_obstacle", "val_imitation", "val_final_error_m"} <= set(
        rows[-1])
    assert list((tmp_path / "split" / "tb").iterdir())  # TensorBoard events


def test_a_killed_cosine_run_resumes_to_the_same_weights(small_store, tmp_path,
                                                         monkeypatch):
    import pilot.policy.train as train_module

    whole = train(config(small_store, tmp_path / "whole", 2, lr_schedule="cosine"),
                  progress=False)
    real, calls = train_module.evaluate_loss, []

    def dies_in_epoch_2(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt  # killed before epoch 2 is saved
        return real(*args, **kwargs)

    monkeypatch.setattr(train_module, "evaluate_loss", dies_in_epoch_2)
    run = config(small_store, tmp_path / "killed", 2, lr_schedule="cosine")
    with pytest.raises(KeyboardInterrupt):
        train(run, progress=False)
    monkeypatch.undo()
    assert load_checkpoint(tmp_path / "killed" / "model.safetensors")[1]["epochs"] == 1
    resumed = train(run, resume=True, progress=False)
    a, b = load_checkpoint(whole.checkpoint)[0], load_checkpoint(resumed.checkpoint)[0]
    for (name, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items(), strict=True):
        assert torch.equal(x, y), name
    with pytest.raises(ValueError, match="epochs"):  # the schedule spans the epochs
        train(config(small_store, tmp_path / "killed", 3, lr_schedule="cosine"), resume=True,
              progress=False)


def test_resume_refuses_a_changed_config_and_a_fresh_run_an_existing_dir(small_store,
                                                                         tmp_path):
    train(config(small_store, tmp_path / "run", 1), progress=False)
    with pytest.raises(ValueError, match=r"other settings \(learning_rate\)"):
        train(config(small_store, tmp_path / "run", 1, learning_rate=1e-3), resume=True,
              progress=False)
    with pytest.raises(ValueError, match="already holds a run"):
        train(config(small_store, tmp_path / "run", 1), progress=False)


def test_trained_student_flies_an_evaluation_episode(small_store, tmp_path):
    result = train(config(small_store, tmp_path / "run", 1), progress=False)
    out = tmp_path / "eval"
    assert main(["evaluate", "--planner", "pilot-h5", "--checkpoint", str(result.checkpoint),
                 "--arena", "sparse", "--trials", "1", "--out", str(out),
                 "--no-progress"]) == 0
    line = json.loads((out / "trials.jsonl").read_text())
    assert line["planner"] == "pilot-h5" and line["plans"] > 0


def test_yaml_config_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("epochs: 3\nlearning_rat: 0.1\n")
    assert main(["train", "--config", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "learning_rat" in err[0]
    bad.write_text("epochs: [1\n")
    assert main(["train", "--config", str(bad)]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_split_holds_out_the_last_episodes():
    train_ep, val_ep = split_episodes(10, 0.2)
    assert train_ep.tolist() == list(range(8)) and val_ep.tolist() == [8, 9]
    assert split_episodes(1, 0.5)[1].size == 0
