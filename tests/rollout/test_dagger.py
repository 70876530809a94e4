"""Toy-scale DAgger: 2 expert episodes → a tiny student → DAgger rounds of 2 episodes."""

from __future__ import annotations

import json

import numpy as np
import pytest

import pilot.rollout.dagger as dagger_module
from pilot.cli import main
from pilot.data.schema import STEP_ARRAYS
from pilot.data.store import DemoStore
from pilot.errors import ConfigError
from pilot.policy.checkpoint import load_checkpoint
from pilot.policy.config import TrainConfig
from pilot.policy.train import train
from pilot.rollout.dagger import DaggerConfig, dagger

TINY_YAML = """\
policy: {variant: pilot, encoder_width: 4, tcn_channels: 16, mlp_hidden: 32}
epochs: 1
batch_size: 16
window: 4
validation_fraction: 0.5
threads: 1
"""


@pytest.fixture(scope="module")
def student(small_store, tmp_path_factory):
    """A tiny student trained 1 epoch on the two expert episodes, and its config file."""
    root = tmp_path_factory.mktemp("dagger")
    yaml = root / "tiny.yaml"
    yaml.write_text(TINY_YAML)
    run = train(TrainConfig.load(yaml, dataset=str(small_store), out=str(root / "init")),
                progress=False)
    return str(run.checkpoint), str(yaml)


def config(small_store, student, out, **kw) -> DaggerConfig:
    checkpoint, yaml = student
    settings = {"rounds": 1, "episodes": 2, "epochs": 1, "eval_episodes": 0,
                "progress": False, **kw}
    return DaggerConfig(data=[str(small_store)], init=checkpoint, train=yaml, out=str(out),
                        **settings)


def arrays(path) -> dict[str, np.ndarray]:
    store = DemoStore(path)
    names = [*STEP_ARRAYS, "episode_ends", "episode_seed", "episode_outcome"]
    return {name: store.read(name) for name in names}


@pytest.mark.slow
def test_a_round_flies_labels_appends_and_retrains(small_store, student, tmp_path, capsys):
    result = dagger(config(small_store, student, tmp_path / "run", eval_episodes=1))
    out = tmp_path / "run"
    assert main(["dataset", "check", str(out / "dagger.zarr")]) == 0
    store = DemoStore(out / "dagger.zarr")
    assert store.committed.episodes == 2
    np.testing.assert_array_equal(store.read("episode_seed"), [100_000, 100_001])
    row = result.rounds[0]
    assert row["round"] == 1 and row["beta"] == 0.5 and row["episodes"] == 2
    assert row["sr_held_out"] is not None and row["steps_total"] == store.committed.steps
    assert json.loads((out / "rounds.jsonl").read_text().splitlines()[0]) == row
    assert "round 1: β 0.5" in capsys.readouterr().out
    _, info = load_checkpoint(out / "round-1" / "model.safetensors")
    assert info["epochs"] == 1
    saved = json.loads((out / "round-1" / "config.json").read_text())["train"]
    assert saved["dataset"] == [str(small_store), str(out / "dagger.zarr")]
    assert saved["init"] == student[0] and saved["success_only"] == [True, False]
    assert (out / "round-1" / "model.onnx").is_file() and list((out / "tb").iterdir())
    # round 0's held-out SR is measured too, and the chosen round is named
    zero = json.loads((out / "round-0.json").read_text())
    assert zero["round"] == 0 and zero["sr_held_out"] is not None
    best = max((zero, row), key=lambda r: (r["sr_held_out"], -r["round"]))
    assert result.chosen["round"] == best["round"]
    assert json.loads((out / "chosen.json").read_text()) == result.chosen
    # the labels are the expert's, from the states the mixture flew into
    steps = store.read("control_points_h")
    assert np.all(np.abs(steps[:, 0, 0]) < 1e-4)  # each plan starts at the vehicle
    # a finished round is not redone: the same command reports it and writes nothing
    before = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    again = dagger(config(small_store, student, tmp_path / "run", eval_episodes=1))
    assert again.rounds == result.rounds
    after = {p: p.stat().st_mtime_ns for p in out.rglob("*") if p.is_file()}
    assert after == before


@pytest.mark.slow
def test_a_killed_round_resumes_to_the_store_of_an_uninterrupted_one(
        small_store, student, tmp_path, monkeypatch):
    whole = dagger(config(small_store, student, tmp_path / "whole", workers=2))
    real, calls = dagger_module.dagger_episode, []

    def killed_in_episode_2(*args):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args)

    monkeypatch.setattr(dagger_module, "dagger_episode", killed_in_episode_2)
    with pytest.raises(KeyboardInterrupt):
        dagger(config(small_store, student, tmp_path / "killed"))
    monkeypatch.undo()
    assert DemoStore(tmp_path / "killed" / "dagger.zarr").committed.episodes == 1
    assert not (tmp_path / "killed" / "rounds.jsonl").exists()
    resumed = dagger(config(small_store, student, tmp_path / "killed"))
    a, b = arrays(tmp_path / "whole" / "dagger.zarr"), arrays(tmp_path / "killed" / "dagger.zarr")
    for name in a:  # one seed, one store: whatever the worker count or the interruption
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
    x, _ = load_checkpoint(tmp_path / "whole" / "round-1" / "model.safetensors")
    y, _ = load_checkpoint(tmp_path / "killed" / "round-1" / "model.safetensors")
    for (name, p), (_, q) in zip(x.state_dict().items(), y.state_dict().items(), strict=True):
        assert np.array_equal(p.numpy(), q.numpy()), name
    assert resumed.rounds[0]["sr_flown"] == whole.rounds[0]["sr_flown"]
    # its times are the resuming process's share only, and the row says so
    assert resumed.rounds[0]["resumed"] and not whole.rounds[0]["resumed"]
    last = dagger(config(small_store, student, tmp_path / "killed", select="last"))
    assert last.chosen["round"] == 1  # select is a run-only setting: no new round
    assert last.chosen["checkpoint"].endswith("round-1/model.safetensors")


@pytest.mark.slow
def test_other_settings_are_refused_and_a_bad_config_is_one_line(small_store, student,
                                                                 tmp_path, capsys):
    dagger(config(small_store, student, tmp_path / "run"))
    with pytest.raises(ValueError, match=r"other settings .*beta"):
        dagger(config(small_store, student, tmp_path / "run", beta=0.7))
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"data: [{small_store}]\ninit: {student[0]}\ntrain: {student[1]}\n"
                   f"beta: 2\n")
    assert main(["dagger", "--config", str(bad)]) == 2
    assert "DaggerConfig.beta=2 is outside its domain 0 ≤ x ≤ 1" in capsys.readouterr().err
    bad.write_text(f"data: [{small_store}]\ninit: {student[0]}\ntrain: {student[1]}\n"
                   f"planner: straight\n")
    assert main(["dagger", "--config", str(bad)]) == 2
    assert "labeller is the privileged expert" in capsys.readouterr().err


def test_a_setting_outside_its_domain_is_one_config_error():
    given = {"data": ["d.zarr"], "init": "m.safetensors", "train": "t.yaml"}
    for bad, message in (({"rounds": 0}, "DaggerConfig.rounds=0 is outside its domain"),
                         ({"learning_rate": 0.0}, "learning_rate=0.0 is outside its domain 0 <"),
                         ({"eval_episodes": -1}, "eval_episodes=-1 is outside its domain"),
                         ({"beta": "half"}, "beta must be a number in"),
                         ({"epochs": 1.5}, "epochs must be a positive integer")):
        with pytest.raises(ConfigError, match=message):
            DaggerConfig.from_dict({**given, **bad})
    assert DaggerConfig.from_dict({**given, "eval_episodes": 0}).eval_episodes == 0


@pytest.mark.slow
def test_a_pilot_s_student_is_flown_and_retrained_as_pilot_s(small_store, tmp_path):
    """The planner that flies the rounds is the init checkpoint's variant (PILOT-S has no
    TCN; the ``pilot`` planner would refuse its export)."""
    yaml = tmp_path / "tiny-s.yaml"
    yaml.write_text(TINY_YAML.replace("variant: pilot,", "variant: pilot-s,"))
    init = train(TrainConfig.load(yaml, dataset=str(small_store), out=str(tmp_path / "init")),
                 progress=False)
    result = dagger(config(small_store, (str(init.checkpoint), str(yaml)), tmp_path / "run",
                           episodes=1, eval_episodes=1))
    assert result.rounds[0]["episodes"] == 1 and result.rounds[0]["sr_held_out"] is not None
    model, _ = load_checkpoint(tmp_path / "run" / "round-1" / "model.safetensors")
    assert model.config.variant == "pilot-s"
