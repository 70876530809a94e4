"""Every student variant on every platform, end to end at toy scale: collect 2 episodes →
train 1 epoch → fly 1 (short) trial on its ONNX export → the export computes what torch
computes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from pilot.deploy import Runtime
from pilot.deploy.export import export_onnx
from pilot.planners import make
from pilot.policy.checkpoint import load_checkpoint
from pilot.policy.config import VARIANTS, TrainConfig
from pilot.policy.train import train
from pilot.rollout import CollectConfig, collect
from pilot.sim import EpisodeConfig, run_episode
from pilot.world import make_arena

TINY = {"encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}


@pytest.fixture(scope="module", params=["quadrotor", "fixedwing"])
def store(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "demos.zarr"
    collect(CollectConfig(platform=request.param, episodes=2, out=str(out), progress=False))
    return request.param, out


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_collect_train_fly_export(store, variant, tmp_path):
    platform, path = store
    run = train(TrainConfig(dataset=str(path), out=str(tmp_path / "run"), epochs=1,
                            policy={"variant": variant, **TINY}, batch_size=16, window=4,
                            validation_fraction=0.5, threads=1, device="cpu"), progress=False)
    assert run.epochs == 1 and np.isfinite(run.history[-1]["train_imitation"])
    onnx = export_onnx(run.checkpoint, tmp_path / "model.onnx")

    planner = make(variant, checkpoint=str(onnx))
    arena = make_arena(platform, "sparse", 1000)
    log = run_episode(planner, arena, 1000, platform, EpisodeConfig(time_limit_factor=0.1))
    assert log.outcome is not None and len(log.t) > 1

    model, _ = load_checkpoint(run.checkpoint)
    runtime, k = Runtime(onnx), model.config.history
    rng = np.random.default_rng(0)
    depth = rng.uniform(0.5, 7.0, size=(64, 112)).astype(np.float32)
    velocity, goal = rng.normal(size=3), rng.normal(size=3) * 5
    with torch.no_grad():
        eager = model(torch.from_numpy(np.stack([depth] * k))[None],
                      torch.tensor(np.stack([velocity] * k), dtype=torch.float32)[None],
                      torch.tensor(goal, dtype=torch.float32)[None])[0].numpy()
    np.testing.assert_allclose(runtime.step(depth, velocity, goal), eager, atol=1e-4)
