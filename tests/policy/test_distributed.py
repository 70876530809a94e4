"""Data-parallel training: ``torchrun --nproc_per_node 2 -m pilot.cli train`` on 2 CPU ranks
(gloo) against one process with the same global batch."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import torch
import yaml

from pilot.policy.checkpoint import load_checkpoint
from pilot.policy.config import TrainConfig
from pilot.policy.train import batch_indices, train

pytestmark = pytest.mark.slow  # see pyproject: the slow tier

#: the tiny student of the training tests (its base width runs the encoder without
#: channels_last, see pilot.policy.model)
TINY = {"variant": "pilot-h5", "encoder_width": 4, "tcn_channels": 16, "mlp_hidden": 32}
#: 2 ranks against 1 process after 3 Adam steps, in units of the median weight change:
#: float32 sums taken in another order differ in the 6th digit (as they do in one process
#: when the batch is reordered), and Adam turns that into whole steps only for the weights
#: whose gradients are near zero; so the median difference stays under 1 % of a step and
#: 99 % of the weights under 10 %, while a rank that skipped the loss weighting or the
#: synchronised batch norm errs by a tenth of its gradient everywhere
MEDIAN_TOLERANCE, P99_TOLERANCE = 0.01, 0.10


def settings(store, out, epochs: int) -> dict:
    return {"dataset": str(store), "out": str(out), "policy": TINY, "epochs": epochs,
            "batch_size": 28, "window": 4, "validation_fraction": 0.5, "threads": 1,
            "learning_rate": 1e-3, "device": "cpu"}  # 21 training windows: 3 batches of 7


def torchrun(tmp_path, config: dict, *extra: str) -> None:
    path = tmp_path / f"{os.path.basename(config['out'])}.yaml"
    path.write_text(yaml.safe_dump(config))
    command = [sys.executable, "-m", "torch.distributed.run", "--standalone",
               "--nproc_per_node", "2", "-m", "pilot.cli", "train", "--config", str(path),
               "--no-progress", *extra]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert done.returncode == 0, done.stderr[-3000:]


def weights(out) -> dict[str, torch.Tensor]:
    model, _ = load_checkpoint(out / "model.safetensors")
    return model.state_dict()


def test_each_rank_takes_its_share_of_every_global_batch():
    one = batch_indices(21, 4, 7, 3, True)
    ranks = [batch_indices(21, 4, 7, 3, True, r, 2) for r in (0, 1)]
    assert len(ranks[0]) == len(ranks[1]) == len(one) - 1  # the 1-window remainder left out
    for whole, a, b in zip(one, *ranks, strict=False):
        assert sorted(a + b) == sorted(whole) and not set(a) & set(b)


def test_two_ranks_match_one_process_with_the_same_global_batch(small_store, tmp_path):
    torchrun(tmp_path, settings(small_store, tmp_path / "ddp", 1))
    single = train(TrainConfig(**settings(small_store, tmp_path / "one", 1)), progress=False)
    initial = train(TrainConfig(**{**settings(small_store, tmp_path / "zero", 1),
                                   "learning_rate": 1e-12}), progress=False)
    ddp, one, start = weights(tmp_path / "ddp"), weights(single.out), weights(initial.out)
    learnt = [k for k in one if k.endswith(("weight", "bias"))]
    step = torch.cat([(one[k] - start[k]).abs().flatten() for k in learnt]).median()
    error = torch.cat([(ddp[k] - one[k]).abs().flatten() for k in learnt]) / step
    assert step > 1e-4  # the weights moved
    assert error.median() < MEDIAN_TOLERANCE, error.median()
    assert error.quantile(0.99) < P99_TOLERANCE, error.quantile(0.99)
    for key in set(one) - set(learnt):  # batch-norm statistics over the global batch
        assert torch.allclose(ddp[key].float(), one[key].float(), rtol=1e-3, atol=1e-4), key


def test_a_killed_ddp_run_resumes_to_the_same_weights(small_store, tmp_path):
    torchrun(tmp_path, settings(small_store, tmp_path / "whole", 2))
    torchrun(tmp_path, settings(small_store, tmp_path / "split", 1))
    torchrun(tmp_path, settings(small_store, tmp_path / "split", 2), "--resume")
    whole, split = weights(tmp_path / "whole"), weights(tmp_path / "split")
    for key in whole:
        assert torch.equal(whole[key], split[key]), key


def test_the_device_is_cuda_only_where_torch_sees_one():
    from pilot.errors import ConfigError
    from pilot.policy.distributed import resolve_device

    if torch.cuda.is_available():
        assert resolve_device("auto").type == "cuda"
    else:
        assert resolve_device("auto").type == "cpu"
        with pytest.raises(ConfigError, match="torch sees no CUDA device"):
            resolve_device("cuda")
    with pytest.raises(ConfigError, match="device"):
        TrainConfig(device="tpu")
