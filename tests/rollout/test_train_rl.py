"""``pilot train-rl`` at toy scale: a run, its files, a resume that continues it, and the
guards on the run directory."""

from __future__ import annotations

import json

import pytest

from pilot.baselines.navrl.network import load_network
from pilot.errors import ConfigError
from pilot.rollout.train_rl import RLConfig, train_rl

pytestmark = pytest.mark.slow  # see pyproject: the slow tier


def toy(out, total_steps: int) -> RLConfig:
    return RLConfig(out=str(out), total_steps=total_steps, envs=2, n_steps=64, batch_size=64,
                    epochs=1, eval_every_steps=128, eval_episodes=1)


def test_a_run_writes_its_files_and_resumes(tmp_path):
    out = tmp_path / "run"
    record = train_rl(toy(out, 128), progress=False)
    assert record["steps"] == 128
    for name in ("last.zip", "vecnormalize.pkl", "best.safetensors", "model.safetensors",
                 "config.json", "history.jsonl"):
        assert (out / name).is_file(), name
    assert list((out / "tb").rglob("events.out.tfevents.*"))
    load_network(out / "best.safetensors")

    with pytest.raises(ConfigError, match="--resume"):
        train_rl(toy(out, 256), progress=False)
    record = train_rl(toy(out, 256), resume=True, progress=False)
    assert record["steps"] == 256
    history = [json.loads(line) for line in (out / "history.jsonl").read_text().splitlines()]
    assert [h["steps"] for h in history] == [128, 256]
    assert history[1]["wall_s"] >= history[0]["wall_s"]


def test_resume_needs_a_run_and_the_config_is_checked(tmp_path):
    with pytest.raises(ConfigError, match="no run to continue"):
        train_rl(toy(tmp_path / "empty", 128), resume=True, progress=False)
    with pytest.raises(ConfigError, match="envs"):
        RLConfig(out=str(tmp_path), envs=0)
