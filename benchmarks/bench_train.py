"""Training throughput: samples per second (forward + backward + Adam step) of the CPU and
the paper presets, on synthetic windows of the real shapes, side by side in one run.

A batch is 64 samples = 8 windows of 8 consecutive steps, k = 10: 8 × 17 frames encoded
(the shared frames once), the full loss. Reports the median step over ``--steps`` steps
after 2 warm-up steps, with and without bf16 autocast.

    python benchmarks/bench_train.py [--steps 8] [--threads 2]
        [--out benchmarks/results/bench_train.json]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import torch
from pilot.expert.polytope import inner_polytope

from common import machine, write_result
from pilot.policy.config import LossWeights, PolicyConfig
from pilot.policy.loss import PilotLoss
from pilot.policy.model import PilotPolicy
from pilot.policy.train import _step_loss, _Windows


def synthetic_batch(config: PolicyConfig, windows: int, window: int) -> dict:
    g = torch.Generator().manual_seed(0)
    T = window + config.history - 1
    normals, _ = inner_polytope(3, 8, 0.35)
    n = torch.tensor(normals, dtype=torch.float32)
    return {
        "depth_m": torch.rand(windows, T, config.depth_height, config.depth_width,
                              generator=g) * 7,
        "velocity_h": torch.randn(windows, T, 3, generator=g),
        "goal_h": torch.randn(windows, window, 3, generator=g) * 10,
        "valid": torch.ones(windows, window),
        "control_points_h": torch.randn(windows, window, 3, 6, 3, generator=g),
        "accel_cmd_h": torch.randn(windows, window, 15, 3, generator=g),
        "halfspace_normals_h": torch.randn(windows, window, 15, 10, 3, generator=g),
        "halfspace_offsets_h": torch.randn(windows, window, 15, 10, generator=g),
        "velocity_normals_h": n.expand(windows, window, *n.shape),
        "acceleration_normals_h": n.expand(windows, window, *n.shape),
        "headings_h": torch.zeros(windows, window, 13, 3),
    }


def measure(preset: str, bf16: bool, steps: int, windows: int = 8, window: int = 8) -> dict:
    config = PolicyConfig.from_variant("pilot", preset)
    model = PilotPolicy(config).train()
    _, bounds = inner_polytope(3, 8, 0.35)
    loss_fn = PilotLoss(config, LossWeights(), 3 * bounds, 4 * bounds, 0.0)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4)
    batch = synthetic_batch(config, windows, window)
    times = []
    for i in range(steps + 2):
        started = time.perf_counter()
        total, _, _, _ = _step_loss(_Windows(model), loss_fn, batch, bf16)
        optimizer.zero_grad(set_to_none=True)
        total.backward()
        optimizer.step()
        if i >= 2:
            times.append(time.perf_counter() - started)
    median = statistics.median(times)
    samples = windows * window
    return {"preset": preset, "bf16": bf16, "encoder_width": config.encoder_width,
            "parameters": sum(p.numel() for p in model.parameters()),
            "batch_samples": samples, "frames_encoded": windows * (window + config.history - 1),
            "median_step_s": median, "samples_per_s": samples / median,
            "p95_step_s": float(np.percentile(times, 95))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=8)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", default="benchmarks/results/bench_train.json")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    runs = [measure(preset, bf16, args.steps) for preset in ("cpu", "paper")
            for bf16 in (False, True)]
    cpu, paper = runs[0], runs[2]
    write_result({"benchmark": "train", "machine": {**machine(), "torch": torch.__version__,
                                                    "torch_threads": args.threads},
                  "runs": runs, "cpu_over_paper_speed": cpu["samples_per_s"]
                  / paper["samples_per_s"]}, args.out)


if __name__ == "__main__":
    main()
