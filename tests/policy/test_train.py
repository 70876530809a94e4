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


@pytest.mark.slow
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
    # a run saved before a config field existed resumes (the field reads as its default),
    # and so does one saved with a removed experiment's field at its neutral value
    saved = json.loads((tmp_path / "run" / "config.json").read_text())
    del saved["train"]["mirror"]
    saved["train"]["opening_targets"] = None
    saved["policy"].update(opening_head=False, encoder_columns=1)
    (tmp_path / "run" / "config.json").write_text(json.dumps(saved))
    resumed = train(config(small_store, tmp_path / "run", 1), resume=True, progress=False)
    assert resumed.epochs == 1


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


def _same_weights(a_path, b_path):
    a, b = load_checkpoint(a_path)[0], load_checkpoint(b_path)[0]
    for (name, x), (_, y) in zip(a.state_dict().items(), b.state_dict().items(), strict=True):
        assert torch.equal(x, y), name


@pytest.mark.slow
def test_killed_between_the_state_and_the_checkpoint_resumes_to_the_same_weights(
        small_store, tmp_path, monkeypatch):
    """The resume unit is one file: a kill after it is committed and before the planners'
    checkpoint is rewritten resumes from the unit (epoch 2), not from stale weights."""
    import pilot.policy.train as train_module

    whole = train(config(small_store, tmp_path / "whole", 3), progress=False)
    real, calls = train_module.save_checkpoint, []

    def dies_on_the_second(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(train_module, "save_checkpoint", dies_on_the_second)
    run = config(small_store, tmp_path / "killed", 3)
    with pytest.raises(KeyboardInterrupt):
        train(run, progress=False)
    monkeypatch.undo()
    # the planners' file still says epoch 1; the unit holds epoch 2
    assert load_checkpoint(tmp_path / "killed" / "model.safetensors")[1]["epochs"] == 1
    resumed = train(run, resume=True, progress=False)
    assert [r["epoch"] for r in resumed.history] == [1, 2, 3]
    _same_weights(whole.checkpoint, resumed.checkpoint)


def test_a_full_disk_is_one_oserror_keeps_the_last_epoch_and_resumes(small_store, tmp_path,
                                                                      monkeypatch):
    import pilot.policy.train as train_module

    whole = train(config(small_store, tmp_path / "whole", 2), progress=False)
    real, calls = torch.save, []

    def disk_full_on_the_second(obj, f, *args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            open(f, "wb").write(b"partial")  # torch leaves a partial file behind
            raise RuntimeError("PytorchStreamWriter failed writing file data/3: file write "
                               "failed")
        return real(obj, f, *args, **kwargs)

    monkeypatch.setattr(train_module.torch, "save", disk_full_on_the_second)
    run = config(small_store, tmp_path / "full", 2)
    with pytest.raises(OSError, match="cannot write the training state") as err:
        train(run, progress=False)
    monkeypatch.undo()
    assert "\n" not in str(err.value)
    assert not list((tmp_path / "full").glob("*.tmp"))
    assert load_checkpoint(tmp_path / "full" / "model.safetensors")[1]["epochs"] == 1
    _same_weights(whole.checkpoint, train(run, resume=True, progress=False).checkpoint)


def test_a_non_finite_loss_stops_the_run_naming_epoch_and_batch(small_store, tmp_path,
                                                                 monkeypatch):
    import pilot.policy.train as train_module
    from pilot.errors import NonFiniteError

    real_loss, real_commit, committed = train_module._step_loss, train_module._commit_state, []

    def commit(*args, **kwargs):
        real_commit(*args, **kwargs)
        committed.append(1)

    def nan_after_epoch_1(*args, **kwargs):
        total, *rest = real_loss(*args, **kwargs)
        return (total * float("nan") if committed else total), *rest

    monkeypatch.setattr(train_module, "_commit_state", commit)
    monkeypatch.setattr(train_module, "_step_loss", nan_after_epoch_1)
    run = config(small_store, tmp_path / "nan", 3)
    with pytest.raises(NonFiniteError, match=r"^epoch 2 batch 1: the loss is nan") as err:
        train(run, progress=False)
    assert "keeps the last complete epoch (1)" in str(err.value)
    monkeypatch.undo()
    state = torch.load(tmp_path / "nan" / "train_state.pt", weights_only=False)
    assert state["epoch"] == 1
    assert load_checkpoint(tmp_path / "nan" / "model.safetensors")[1]["epochs"] == 1


def test_non_finite_weights_are_refused_by_load_and_export(tmp_path, capsys):
    from pilot.errors import CheckpointError
    from pilot.policy.checkpoint import save_checkpoint
    from pilot.policy.config import PolicyConfig
    from pilot.policy.model import PilotPolicy

    model = PilotPolicy(PolicyConfig.from_variant("pilot-h5", **{
        k: v for k, v in TINY.items() if k != "variant"}))
    with torch.no_grad():
        next(model.parameters())[0].fill_(float("nan"))
    path = save_checkpoint(model, tmp_path / "nan.safetensors")
    with pytest.raises(CheckpointError, match="non-finite weights"):
        load_checkpoint(path)
    assert main(["export", "--checkpoint", str(path), "--out", str(tmp_path / "m.onnx")]) == 2
    assert "non-finite weights" in capsys.readouterr().err
    assert not (tmp_path / "m.onnx").exists()


@pytest.mark.parametrize("field", ["learning_rate", "validation_fraction", "loss"])
@pytest.mark.parametrize("value", [float("nan"), float("inf")])
def test_non_finite_config_values_are_refused(field, value):
    from pilot.errors import ConfigError

    given = {"obstacle": value} if field == "loss" else value
    with pytest.raises(ConfigError, match=field):
        TrainConfig(policy=TINY, **{field: given})


@pytest.mark.slow
def test_a_run_killed_in_its_first_epoch_does_not_block_a_plain_rerun(small_store, tmp_path,
                                                                       monkeypatch):
    import pilot.policy.train as train_module

    def dies(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(train_module, "_step_loss", dies)
    run = config(small_store, tmp_path / "stub", 1)
    with pytest.raises(KeyboardInterrupt):
        train(run, progress=False)
    monkeypatch.undo()
    assert (tmp_path / "stub" / "config.json").exists()  # a stub without a training state
    assert train(run, progress=False).epochs == 1  # no --resume needed, none refused
    assert train(run, resume=True, progress=False).epochs == 1  # nothing left to do


def test_a_warm_start_begins_at_its_init_checkpoint(small_store, tmp_path):
    first = train(config(small_store, tmp_path / "first", 1), progress=False)
    still = train(config(small_store, tmp_path / "warm", 1, init=str(first.checkpoint),
                         learning_rate=1e-30), progress=False)
    fresh = train(config(small_store, tmp_path / "fresh", 1, learning_rate=1e-30),
                  progress=False)
    a, b, c = (dict(load_checkpoint(r.checkpoint)[0].named_parameters())
               for r in (first, still, fresh))
    for name in a:  # a learning rate of 1e-30 moves nothing: b is a's weights
        assert torch.equal(a[name], b[name]), name
    assert not all(torch.equal(a[name], c[name]) for name in a)


def test_a_warm_start_of_another_layout_is_one_line(small_store, tmp_path):
    first = train(config(small_store, tmp_path / "first", 1), progress=False)
    other = TrainConfig(dataset=str(small_store), out=str(tmp_path / "other"),
                        policy={**TINY, "mlp_hidden": 16}, epochs=1, batch_size=16, window=4,
                        init=str(first.checkpoint))
    with pytest.raises(ValueError, match="init checkpoint") as excinfo:
        train(other, progress=False)
    assert "\n" not in str(excinfo.value)


def test_mirror_puts_the_mirror_images_in_the_target_statistics(small_store,
                                                                 tmp_path):
    plain = train(config(small_store, tmp_path / "plain", 1), progress=False)
    mirrored = train(config(small_store, tmp_path / "mirror", 1, mirror=True), progress=False)
    a, _ = load_checkpoint(plain.checkpoint)
    b, _ = load_checkpoint(mirrored.checkpoint)
    # the mirror images enter the target statistics: their mean has no y, x and z unchanged
    mean_a, mean_b = a.target_mean.reshape(-1, 3), b.target_mean.reshape(-1, 3)
    assert float(mean_b[:, 1].abs().max()) < 1e-6 < float(mean_a[:, 1].abs().max())
    torch.testing.assert_close(mean_b[:, [0, 2]], mean_a[:, [0, 2]])
    with pytest.raises(ValueError, match="mirror must be true or false"):
        TrainConfig(policy=TINY, mirror="yes")
