"""``pilot train``: fit the student to a demonstration store (paper Algorithm 1, phase 2).

Batches are ``batch_size / window`` windows of ``window`` consecutive steps
(:class:`~pilot.data.dataset.WindowDataset`): the frames they share are encoded once. The
last ``validation_fraction`` of the episodes are held out. Every epoch ends with a
validation pass and a checkpoint; the run directory holds::

    config.json           the resolved TrainConfig and PolicyConfig (checked on --resume)
    train_state.pt        the resume unit: weights, optimizer, RNG state, epoch, history —
                          one file, replaced atomically (a temporary file, then a rename)
                          after each epoch, so a kill or a full disk leaves the last
                          complete epoch, never weights and counters of two epochs
    model.safetensors     the latest weights for planners (pilot.policy.checkpoint), written
                          from the resume unit after it; ``--resume`` rewrites it from there
    history.jsonl         one line of mean loss terms per epoch (train and validation)
    tb/                   TensorBoard scalars: every loss term per step, validation per epoch

A non-finite loss stops the run with one line naming the epoch and batch; the last
complete epoch stays on disk, resumable.

The shuffling of epoch e is seeded by (seed, e), so ``resume`` after a kill continues to
the same weights as an uninterrupted run (same machine, same thread count). A resumed run
must have the same settings except ``epochs``, which may grow to train longer (constant
learning rate only), and ``device`` and ``workers``.

Where it runs (:mod:`pilot.policy.distributed`): ``device: auto`` takes a CUDA GPU when
torch sees one; ``workers`` DataLoader processes assemble the batches; under ``torchrun
--nproc_per_node N`` the run is data-parallel, each rank taking its share of every global
batch, and rank 0 validates and writes the run directory.
"""

from __future__ import annotations

import json
import math
import time
from contextlib import nullcontext
from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import torch

from pilot.data.dataset import MIRROR_Y, WindowDataset
from pilot.data.store import DemoStore
from pilot.errors import CheckpointError, ConfigError, NonFiniteError
from pilot.policy import distributed
from pilot.policy.checkpoint import load_checkpoint, save_checkpoint
from pilot.policy.config import PolicyConfig, TrainConfig, drop_retired
from pilot.policy.distributed import Ranks
from pilot.policy.loss import TERMS, PilotLoss
from pilot.policy.model import PilotPolicy
from pilot.validation import check_out_dir

#: settings a resumed run may change: they do not change the batches or the loss
RESUME_FREE = ("device", "workers")


@dataclass
class TrainResult:
    out: Path
    checkpoint: Path
    epochs: int  # completed
    history: list[dict[str, Any]]
    wall_s: float  # of this call


def split_episodes(episodes: int, fraction: float) -> tuple[np.ndarray, np.ndarray]:
    """(training, validation) episode indices: the last ``fraction`` held out."""
    held = round(episodes * fraction) if episodes > 1 else 0
    held = min(held, episodes - 1)
    return np.arange(episodes - held), np.arange(episodes - held, episodes)


def batch_indices(size: int, windows: int, seed: int, epoch: int, shuffle: bool,
                  rank: int = 0, world: int = 1) -> list[list[int]]:
    """The window indices of every batch of an epoch on ``rank`` of ``world``: the global
    batches of ``windows`` windows (shuffled by (seed, epoch)), rank r taking windows r,
    r + world, … of each; under DDP a last batch with fewer windows than ranks is left out."""
    generator = torch.Generator().manual_seed(seed * 100_003 + epoch)
    order = (torch.randperm(size, generator=generator) if shuffle else torch.arange(size))
    batches = [order[start:start + windows] for start in range(0, size, windows)]
    return [b[rank::world].tolist() for b in batches if len(b) >= world]


def _stack(items: list[dict[str, torch.Tensor]]) -> dict[str, torch.Tensor]:
    return {key: torch.stack([item[key] for item in items]) for key in items[0]}


def _batches(dataset: WindowDataset, windows: int, seed: int, epoch: int, shuffle: bool,
             ranks: Ranks, workers: int = 0):
    """This rank's batches of an epoch (dicts of stacked windows), on its device."""
    indices = batch_indices(len(dataset), windows, seed, epoch, shuffle, ranks.rank,
                            ranks.world)
    loader = torch.utils.data.DataLoader(dataset, batch_sampler=indices, num_workers=workers,
                                         collate_fn=_stack,
                                         pin_memory=ranks.device.type == "cuda")
    for batch in loader:
        yield {key: value.to(ranks.device, non_blocking=True) for key, value in batch.items()}


class _Windows(torch.nn.Module):
    """``PilotPolicy.forward_windows`` as a module's ``forward``: what DDP wraps."""

    def __init__(self, policy: PilotPolicy) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, depth_m, velocity_h, goal_h):
        return self.policy.forward_windows(depth_m, velocity_h, goal_h)


def _step_loss(model: torch.nn.Module, loss_fn: PilotLoss, batch, bf16: bool,
               ranks: Ranks | None = None):
    """(total, terms, prediction, targets) on the valid steps of a batch of windows; the
    prediction and targets (the per-step entries) flattened from [B, W, ...] to [N, ...].

    ``model``: a :class:`_Windows` (or the DDP around one). Under DDP ``total`` is
    weighted by world × this rank's share of the global batch's valid steps, so that DDP's
    mean of the ranks' gradients is the gradient of the global mean.
    """
    device = batch["depth_m"].device.type
    autocast = torch.autocast(device, dtype=torch.bfloat16) if bf16 else nullcontext()
    with autocast:
        prediction = model(batch["depth_m"], batch["velocity_h"], batch["goal_h"])
    valid = batch["valid"].flatten() > 0
    prediction = prediction.float().flatten(0, 1)[valid]
    targets = {key: value.flatten(0, 1)[valid] for key, value in batch.items()
               if key not in ("depth_m", "velocity_h", "goal_h", "valid")}
    total, terms = loss_fn(prediction, targets)
    if ranks is not None and ranks.world > 1:
        mine = valid.sum().to(torch.float32)
        share = mine / ranks.sum(mine)
        total = total * (ranks.world * share)
        terms = {key: value.detach() * share for key, value in terms.items()}
        terms = dict(zip(terms, ranks.sum(torch.stack(list(terms.values()))), strict=True))
    return total, terms, prediction, targets


#: what a training run's directory holds
RUN_FILES = ("config.json", "history.jsonl", "history.jsonl.tmp", "model.safetensors",
             "train_state.pt", "tb")


def _is_training_config(path: Path) -> bool:
    """Whether ``path`` is a training run's config.json (a mapping of ``train`` and
    ``policy``), as a run stopped in its first epoch leaves it."""
    try:
        saved = json.loads(path.read_text())
    except (OSError, ValueError):
        return False
    return isinstance(saved, dict) and {"train", "policy"} <= set(saved)


def _check_resume(out: Path, resolved: dict[str, Any]) -> None:
    """Refuse to resume with other settings; ``epochs`` may grow (train longer) under a
    constant learning rate (a cosine schedule spans the epochs: changing them changes it).
    A field added to the configs after the run was saved reads as its default; the saved
    training config is read as :meth:`TrainConfig.from_dict` reads an old one (the loss
    weights written out, a removed experiment's neutral fields dropped)."""
    path = out / "config.json"
    try:
        saved = json.loads(path.read_text())
        if not (isinstance(saved, dict) and isinstance(saved.get("train"), dict)
                and isinstance(saved.get("policy"), dict)):
            raise ValueError("not a mapping with 'train' and 'policy' mappings")
    except (OSError, ValueError) as err:
        raise ConfigError(f"{path}: not a training run's config ({err})") from None
    for part, cls in (("train", TrainConfig), ("policy", PolicyConfig)):
        later = {f.name: f.default for f in fields(cls) if f.default is not MISSING}
        saved[part] = {**later, **drop_retired(part, saved.get(part, {}), str(path))}
    saved["train"] = TrainConfig.from_dict(saved["train"], str(path)).to_dict()
    free = RESUME_FREE + (() if resolved["train"]["lr_schedule"] == "cosine" else ("epochs",))
    ignore = lambda d: {**d, "train": {k: v for k, v in d["train"].items()  # noqa: E731
                                       if k not in free}}
    if ignore(saved) != ignore(resolved):
        changed = sorted(k for k in saved["train"]
                         if k not in free and saved["train"][k] != resolved["train"].get(k))
        changed = changed or ["policy"]
        raise ConfigError(f"{out} was trained with other settings ({', '.join(changed)}); use "
                          f"another --out")


def train(config: TrainConfig, resume: bool = False, progress: bool = True) -> TrainResult:
    """Train (or, with ``resume``, continue training) and return the run's outputs (on
    every rank under torchrun; rank 0 writes them)."""
    ranks = distributed.setup(config.device)
    try:
        return _train(config, ranks, resume, progress)
    finally:
        distributed.teardown(ranks)


def _train(config: TrainConfig, ranks: Ranks, resume: bool, progress: bool) -> TrainResult:
    from tqdm import tqdm

    started = time.perf_counter()
    out = check_out_dir(config.out, RUN_FILES, "a training run", overwrite=False, same=True)
    if (out / "config.json").exists() and not _is_training_config(out / "config.json"):
        raise ConfigError(f"{out} holds another kind of run (its config.json); choose another "
                          f"--out")
    policy_config = config.policy_config(dataset_platform(config.dataset))
    resolved = {"train": config.to_dict(), "policy": policy_config.to_dict()}
    checkpoint, state_path = out / "model.safetensors", out / "train_state.pt"
    if resume and (out / "config.json").exists():
        _check_resume(out, resolved)
    elif state_path.exists():
        raise ConfigError(f"{out} already holds a run; pass --resume to continue it or use "
                          f"another --out")
    if config.threads:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)

    every = WindowDataset(config.dataset, policy_config.history, config.window,
                          success_only=config.success_only)
    splits = [[part + a for part in split_episodes(int(b - a), config.validation_fraction)]
              for a, b in zip(every.store_episodes[:-1], every.store_episodes[1:], strict=True)]
    train_ep = np.concatenate([t for t, _ in splits])
    val_ep = np.concatenate([v for _, v in splits])
    train_set = every.subset(train_ep, mirror=config.mirror)
    val_set = every.subset(val_ep) if len(val_ep) else None
    if len(train_set) == 0:
        raise ConfigError(f"{config.dataset}: no training windows (episodes too short or none "
                          f"successful)")
    bounds = train_set.bounds
    loss_fn = PilotLoss(policy_config, config.loss_weights(), bounds["velocity"],
                        bounds["acceleration"], bounds["min_speed"], ranks.device)

    state = _load_state(state_path) if resume and state_path.exists() else None
    if state is not None:
        model = PilotPolicy(policy_config)
        model.load_state_dict(state["model"])
        torch.set_rng_state(state["torch_rng"])
        first_epoch, history = state["epoch"], state["history"]
        if ranks.main:
            _publish(model, checkpoint, state["training"], out, history)
    elif config.init:
        model = _warm_start(config.init, policy_config)
        first_epoch, history = 0, []
    else:
        model = PilotPolicy(policy_config)
        target = "accel_cmd_h" if policy_config.target == "acceleration" else "control_points_h"
        steps = np.concatenate([np.arange(s, s + config.window) for s in train_set.firsts])
        values = train_set.per_step[target][steps].astype(np.float64)
        if config.mirror:  # the statistics of what it trains on: the mirror images too
            values = np.concatenate([values, values * MIRROR_Y[:values.shape[-1]]])
        model.set_target_statistics(values.mean(0), values.std(0))
        first_epoch, history = 0, []
    model.to(ranks.device)
    optimizer = torch.optim.Adam(model.parameters(), lr=config.learning_rate)
    if state is not None:
        optimizer.load_state_dict(state["optimizer"])
    step_model: torch.nn.Module = _Windows(model)
    if ranks.world > 1:
        distributed.synchronise_batchnorm(step_model, ranks.device)
        step_model = torch.nn.parallel.DistributedDataParallel(step_model)
    writer = None
    if ranks.main:
        out.mkdir(parents=True, exist_ok=True)
        (out / "config.json").write_text(json.dumps(resolved, indent=1) + "\n")
        writer = _writer(out)
    ranks.barrier()

    windows = config.batch_size // config.window
    per_epoch = len(batch_indices(len(train_set), windows, config.seed, 0, True, 0,
                                  ranks.world))
    for epoch in range(first_epoch, config.epochs):
        step_model.train()
        sums = dict.fromkeys(TERMS, 0.0)
        count = 0
        bar = tqdm(_batches(train_set, windows, config.seed, epoch, True, ranks,
                            config.workers),
                   total=per_epoch, desc=f"epoch {epoch + 1}/{config.epochs}", unit="batch",
                   disable=not (progress and ranks.main))
        for i, batch in enumerate(bar):
            if config.lr_schedule == "cosine":
                done = (epoch * per_epoch + i) / (config.epochs * per_epoch)
                for group in optimizer.param_groups:
                    group["lr"] = config.learning_rate * 0.5 * (1 + math.cos(math.pi * done))
            total, terms, _, _ = _step_loss(step_model, loss_fn, batch, config.bf16, ranks)
            if not torch.isfinite(total):
                raise NonFiniteError(
                    f"epoch {epoch + 1} batch {i + 1}: the loss is {total.item()} (a non-finite "
                    f"value in the data or a learning rate too high); {out} keeps the last "
                    f"complete epoch ({epoch}), resumable with --resume")
            optimizer.zero_grad(set_to_none=True)
            total.backward()
            optimizer.step()
            count += 1
            values = {key: value.item() for key, value in terms.items()}
            for key, value in values.items():
                sums[key] += value
            if writer:
                step = epoch * per_epoch + i
                for key, value in {**values, "total": total.item()}.items():
                    writer.add_scalar(f"train/{key}", value, step)
            bar.set_postfix(loss=f"{total.item():.4f}")
        row = {"epoch": epoch + 1, **{f"train_{k}": v / max(count, 1) for k, v in sums.items()
                                      if k in terms}}
        if ranks.main:
            if val_set is not None:
                row.update({f"val_{k}": v for k, v in evaluate_loss(
                    model, loss_fn, val_set, windows, config.bf16, ranks.device).items()})
                if writer:
                    for key, value in row.items():
                        if key.startswith("val_"):
                            writer.add_scalar(f"val/{key[4:]}", value, epoch + 1)
            history.append(row)
            training = {"epochs": epoch + 1, "dataset": config.dataset, "seed": config.seed,
                        **row}
            _commit_state(state_path, {"model": model.state_dict(), "training": training,
                                       "optimizer": optimizer.state_dict(),
                                       "torch_rng": torch.get_rng_state(), "epoch": epoch + 1,
                                       "history": history})
            _publish(model, checkpoint, training, out, history)
        ranks.barrier()
    if writer:
        writer.close()
    return TrainResult(out, checkpoint, config.epochs, history, time.perf_counter() - started)


def dataset_platform(dataset: str | list[str]) -> str:
    """The platform the store(s) were flown on (all the same, else ConfigError)."""
    paths = [dataset] if isinstance(dataset, str) else dataset
    platforms = {DemoStore(p).config.get("platform", "quadrotor") for p in paths}
    if len(platforms) != 1:
        raise ConfigError(f"{', '.join(paths)}: demonstrations of {sorted(platforms)}; one "
                          f"student trains on one platform")
    return platforms.pop()


def _warm_start(path: str, policy_config) -> PilotPolicy:
    """The model of checkpoint ``path`` (weights and target statistics), which must have
    this run's policy config."""
    model, _ = load_checkpoint(path)
    model.train()
    if model.config != policy_config:
        raise CheckpointError(f"{path}: init checkpoint is a {model.config.variant} of another "
                              f"layout than this run's {policy_config.variant}; train from "
                              f"scratch or give a checkpoint of this config")
    return model


def _commit_state(path: Path, state: dict[str, Any]) -> None:
    """Write the resume unit atomically; a failed write (a full disk) removes its temporary
    file and raises OSError naming it, the previous unit untouched."""
    tmp = path.with_suffix(".tmp")
    try:
        torch.save(state, tmp)
        tmp.replace(path)
    except (OSError, RuntimeError) as err:  # torch reports a failed write as RuntimeError
        tmp.unlink(missing_ok=True)
        why = getattr(err, "strerror", None) or " ".join(str(err).split())[:200]
        raise OSError(f"{path}: cannot write the training state ({why}); the previous "
                      f"epoch is kept, resumable with --resume") from None


def _load_state(path: Path) -> dict[str, Any]:
    try:
        state = torch.load(path, weights_only=False)
        missing = {"model", "optimizer", "torch_rng", "epoch", "history"} - set(state)
    except Exception as err:  # torch raises many types for a corrupt file
        raise CheckpointError(f"{path}: not a readable training state ({err})") from None
    if missing:
        raise CheckpointError(f"{path}: a training state without {sorted(missing)} (written by "
                              f"an older pilot? start a new run)")
    return state


def _publish(model: PilotPolicy, checkpoint: Path, training: dict[str, Any], out: Path,
             history: list[dict[str, Any]]) -> None:
    """The files derived from the resume unit: the planners' checkpoint and history.jsonl
    (each written atomically)."""
    save_checkpoint(model, checkpoint, training)
    tmp = out / "history.jsonl.tmp"
    tmp.write_text("".join(json.dumps(r) + "\n" for r in history))
    tmp.replace(out / "history.jsonl")


@torch.no_grad()
def evaluate_loss(model: PilotPolicy, loss_fn: PilotLoss, dataset: WindowDataset,
                  windows: int, bf16: bool = False,
                  device: torch.device | None = None) -> dict[str, float]:
    """Mean loss terms over ``dataset`` (eval mode), plus ``final_error_m``: the mean
    distance between the predicted and the expert's last control point (control-point
    targets only)."""
    model.eval()
    sums: dict[str, float] = {}
    count = 0
    ranks = Ranks(0, 1, device or torch.device("cpu"))
    for batch in _batches(dataset, windows, 0, 0, False, ranks):
        _, terms, prediction, targets = _step_loss(_Windows(model), loss_fn, batch, bf16)
        if model.config.target == "control_points":
            expert = targets["control_points_h"]
            error = (prediction[:, -1, -1] - expert[:, -1, -1]).norm(dim=-1).mean()
            terms = {**terms, "final_error_m": error}
        for key, value in terms.items():
            sums[key] = sums.get(key, 0.0) + float(value)
        count += 1
    return {key: value / max(count, 1) for key, value in sums.items()}


def _writer(out: Path):
    """A TensorBoard writer, or None (with one line saying so) without tensorboard."""
    try:
        from torch.utils.tensorboard import SummaryWriter
    except ImportError:
        print("pilot train: tensorboard is not installed; no event files (pip install "
              "tensorboard)")
        return None
    return SummaryWriter(str(out / "tb"))
