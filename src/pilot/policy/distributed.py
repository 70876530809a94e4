"""Where ``pilot train`` runs: the device, and data parallelism under ``torchrun``.

``torchrun --nproc_per_node N -m pilot.cli train --config FILE`` (or ``torchrun
--nproc_per_node N $(which pilot) train …``) starts N ranks; each one
:func:`setup` finds through the ``WORLD_SIZE``/``RANK``/``LOCAL_RANK`` variables torchrun
sets and joins a process group (NCCL on CUDA, gloo on the CPU). Every global batch of the
1-process run is split across the ranks (rank r takes windows r, r + N, …), the gradients
are averaged by :class:`~torch.nn.parallel.DistributedDataParallel`, and the loss of each
rank is weighted by its share of the batch's valid steps: N ranks take the steps one
process would take with the same ``batch_size``, to float round-off.

Batch normalisation is synchronised across the ranks (its statistics over the global
batch, as one process computes them): ``torch.nn.SyncBatchNorm`` on CUDA, and on the CPU,
where torch has no synchronised batch norm, :class:`GlooSyncBatchNorm`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch
import torch.distributed as dist
from torch import nn

from pilot.errors import ConfigError
from pilot.policy.config import DEVICES
from pilot.validation import check_choice


@dataclass(frozen=True)
class Ranks:
    """This process's place in the run: ``rank`` of ``world`` (1: no process group), on
    ``device``."""

    rank: int
    world: int
    device: torch.device

    @property
    def main(self) -> bool:
        """The rank that validates, writes the run directory and shows progress."""
        return self.rank == 0

    def barrier(self) -> None:
        if self.world > 1:
            dist.barrier()

    def sum(self, values: torch.Tensor) -> torch.Tensor:
        """``values`` summed over the ranks (not differentiable; a copy at world 1)."""
        values = values.detach().clone()
        if self.world > 1:
            dist.all_reduce(values)
        return values


def resolve_device(name: str, local_rank: int = 0) -> torch.device:
    """``auto``: CUDA (the local rank's GPU) when torch sees one, else the CPU."""
    check_choice(name, DEVICES, "device")
    if name == "auto":
        name = "cuda" if torch.cuda.is_available() else "cpu"
    if name == "cuda":
        if not torch.cuda.is_available():
            raise ConfigError("device: cuda, but torch sees no CUDA device (device: auto "
                              "picks the CPU then)")
        return torch.device("cuda", local_rank % torch.cuda.device_count())
    return torch.device("cpu")


def setup(device: str) -> Ranks:
    """This process's :class:`Ranks`, joining torchrun's process group when there is one."""
    world = int(os.environ.get("WORLD_SIZE", "1"))
    rank, local = int(os.environ.get("RANK", "0")), int(os.environ.get("LOCAL_RANK", "0"))
    resolved = resolve_device(device, local)
    if world > 1 and not dist.is_initialized():
        if resolved.type == "cuda":
            torch.cuda.set_device(resolved)
        dist.init_process_group("nccl" if resolved.type == "cuda" else "gloo")
    return Ranks(rank, world, resolved)


def teardown(ranks: Ranks) -> None:
    if ranks.world > 1 and dist.is_initialized():
        dist.destroy_process_group()


class _AllReduceSum(torch.autograd.Function):
    """Σ over the ranks, through autograd: the gradient of a sum is the sum of the ranks'
    gradients."""

    @staticmethod
    def forward(ctx, x: torch.Tensor) -> torch.Tensor:
        x = x.clone()
        dist.all_reduce(x)
        return x

    @staticmethod
    def backward(ctx, grad: torch.Tensor) -> torch.Tensor:
        grad = grad.clone()
        dist.all_reduce(grad)
        return grad


class GlooSyncBatchNorm(nn.BatchNorm2d):
    """``BatchNorm2d`` whose training statistics span every rank (CPU, any backend): the
    per-channel count and sum, then the sum of squared deviations, are all-reduced through
    autograd (two passes, as one process computes the variance), so the gradients are those
    of one process holding the whole batch. The same parameters and buffers as
    ``BatchNorm2d`` (checkpoints do not change); eval mode is ``BatchNorm2d``'s."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if not (self.training and dist.is_initialized()):
            return super().forward(x)
        shape = (1, x.shape[1], 1, 1)
        count = torch.full((1,), x.numel() / x.shape[1], dtype=x.dtype)
        total = _AllReduceSum.apply(torch.cat([count, x.sum((0, 2, 3))]))
        n, mean = total[0], total[1:] / total[0]
        deviation = x - mean.view(shape)
        var = _AllReduceSum.apply((deviation * deviation).sum((0, 2, 3))) / n
        with torch.no_grad():
            self.num_batches_tracked += 1
            m = self.momentum
            self.running_mean.mul_(1 - m).add_(m * mean.detach())
            self.running_var.mul_(1 - m).add_(m * var.detach() * n / (n - 1))
        y = deviation * torch.rsqrt(var.view(shape) + self.eps)
        return y * self.weight.view(shape) + self.bias.view(shape)


def synchronise_batchnorm(model: nn.Module, device: torch.device) -> nn.Module:
    """``model`` with its batch norms synchronised across the ranks (in place on the CPU)."""
    if device.type == "cuda":
        return nn.SyncBatchNorm.convert_sync_batchnorm(model)
    for module in model.modules():
        if type(module) is nn.BatchNorm2d:
            module.__class__ = GlooSyncBatchNorm  # same state; only forward differs
    return model


__all__ = ["DEVICES", "GlooSyncBatchNorm", "Ranks", "resolve_device", "setup",
           "synchronise_batchnorm", "teardown"]
