"""Planning-step latency: the expert against the student in torch and on onnxruntime.

Per planning step, median and p95 over the steps of one Dense-arena flight (seed 1000):
(a) the expert, ``obstacle_points=nearest`` (default) and ``all`` (paper-faithful), as
timed by the episode loop; on that flight's recorded observations, for the CPU and the
paper presets, (b) the student in torch eager, full recomputation of the k-frame window,
(c) the same full recomputation on onnxruntime, (d) the streaming runtime
(:class:`pilot.deploy.Runtime`: one frame encoded per step). The student ratios are against
both expert modes, all measured in this one run, 1 thread each (as in a trial worker).
The arithmetic floor: the encoder's multiply-adds per frame × 2 over the machine's
measured single-thread float32 GEMM rate (1024³), measured between the streaming flights
(``--rounds`` passes over the recorded steps, after 1 s of warm-up) so that the ratio
compares one machine state. The memory floor: what reading all the weights
(``weights_mb``) from L3 costs per step, at the rate one thread reads them there
(``weight_read_gb_s``, a GEMV after a cache flush). The paper preset's 46.6 MB pay it
every step; the CPU preset's 1.8 MB fit a core's 2 MB L2 and stay there between steps.

    python benchmarks/bench_latency.py [--checkpoint PATH]
        [--out benchmarks/results/bench_latency.json]
"""

from __future__ import annotations

import argparse
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import torch

from common import machine, stats, write_result
from pilot.deploy import Runtime
from pilot.deploy.export import OPSET, export_onnx
from pilot.planners import make
from pilot.policy.checkpoint import SHIPPED, load_checkpoint, save_checkpoint
from pilot.policy.config import PolicyConfig
from pilot.policy.model import PilotPolicy
from pilot.sim import Episode, run_episode
from pilot.world import make_arena


def record_inputs(arena, seed: int, steps: int):
    """Observations of the expert's own flight (what a student would see there)."""
    episode = Episode(arena, seed)
    observation = episode.reset()
    expert = make("expert")
    expert.reset(episode.context())
    out = []
    while observation is not None and len(out) < steps:
        out.append(observation)
        observation = episode.advance(expert.plan(observation, arena))
    return out


def encoder_flops(model: PilotPolicy) -> float:
    """2 × multiply-adds of the encoder on one frame (convolutions and the stem)."""
    total = 0.0

    def hook(module, inputs, output):
        nonlocal total
        if isinstance(module, torch.nn.Conv2d):
            k = module.kernel_size[0] * module.kernel_size[1]
            total += 2.0 * output.numel() * module.in_channels * k / module.groups

    handles = [m.register_forward_hook(hook) for m in model.encoder.modules()
               if isinstance(m, torch.nn.Conv2d)]
    c = model.config
    with torch.no_grad():
        model.encode(torch.zeros(1, c.depth_height, c.depth_width), torch.zeros(1, 3))
    for h in handles:
        h.remove()
    return total


def gemm_peak_flops(size: int = 1024, repeats: int = 10) -> float:
    a = torch.randn(size, size)
    b = torch.randn(size, size)
    a @ b
    started = time.perf_counter()
    for _ in range(repeats):
        a @ b
    return 2.0 * size**3 * repeats / (time.perf_counter() - started)


def weight_read_bandwidth(nbytes: int, repeats: int = 20) -> float:
    """Bytes/s at which one thread reads ``nbytes`` of float32 weights that are not in its
    L2 cache, as a layer reads its weights once per step (a GEMV after an 8 MB flush)."""
    cols = 1024
    weights = torch.randn(max(1, nbytes // (4 * cols)), cols)
    x = torch.ones(cols)
    flush = torch.ones(2_000_000)
    times = []
    for _ in range(repeats):
        flush.add_(1.0)  # evicts the weights from L2 (they stay in L3, as between steps)
        started = time.perf_counter()
        torch.mv(weights, x)
        times.append(time.perf_counter() - started)
    return weights.numel() * 4 / float(np.median(times))


class Full(torch.nn.Module):
    def __init__(self, model):
        super().__init__()
        self.model = model

    def forward(self, depth, velocity, goal):
        return self.model(depth, velocity, goal)


def student_timings(model: PilotPolicy, checkpoint: Path, observations, tmp: Path,
                    rounds: int) -> dict:
    import onnxruntime as ort

    k = model.config.history
    frames = [torch.tensor(o.depth_m[-k:])[None] for o in observations]
    velocities = [torch.tensor(np.repeat(o.velocity_h[None], k, 0),
                               dtype=torch.float32)[None] for o in observations]
    goals = [torch.tensor(o.goal_h, dtype=torch.float32)[None] for o in observations]
    eager = []
    with torch.no_grad():
        for d, v, g in zip(frames, velocities, goals, strict=True):
            started = time.perf_counter()
            model(d, v, g)
            eager.append(time.perf_counter() - started)
    full_path = tmp / f"full-{model.config.encoder_width}.onnx"
    with torch.no_grad(), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(Full(model).eval(), (frames[0], velocities[0], goals[0]),
                          str(full_path), dynamo=False, opset_version=OPSET,
                          input_names=["depth", "velocity", "goal"])
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    session = ort.InferenceSession(str(full_path), options, providers=["CPUExecutionProvider"])
    full = []
    for d, v, g in zip(frames, velocities, goals, strict=True):
        feed = {"depth": d.numpy(), "velocity": v.numpy(), "goal": g.numpy()}
        started = time.perf_counter()
        session.run(None, feed)
        full.append(time.perf_counter() - started)
    runtime = Runtime(export_onnx(checkpoint, tmp / f"stream-{model.config.encoder_width}.onnx"))
    # what the onboard loop hands over (the Observation's heading-frame properties cost
    # tens of µs of Python each, which is the simulator's, not the runtime's)
    inputs = [(o.depth_m[-1], o.velocity_h, o.goal_h) for o in observations]
    streaming, flight_medians, peaks = [], [], []
    started = time.perf_counter()
    while time.perf_counter() - started < 1.0:  # warm up (clock, caches)
        runtime.step(*inputs[0])
    for _ in range(rounds):  # flights alternate with the GEMM rate, so both see one machine
        peaks.append(gemm_peak_flops(repeats=3))
        runtime.reset()
        flight = []
        for step_inputs in inputs:
            started = time.perf_counter()
            runtime.step(*step_inputs)
            flight.append(time.perf_counter() - started)
        streaming += flight
        flight_medians.append(float(np.median(flight)))
    return {"torch_eager_full": stats(eager[2:]), "onnx_full": stats(full[2:]),
            "onnx_streaming": {**stats(streaming), "flights": rounds,
                               "flight_medians_ms": [1e3 * t for t in flight_medians]},
            "gemm_peak_gflops_beside_streaming": float(np.median(peaks)) / 1e9,
            "gemm_gflops_before_each_flight": [p / 1e9 for p in peaks]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkpoint", default=str(SHIPPED))
    parser.add_argument("--steps", type=int, default=80)
    parser.add_argument("--rounds", type=int, default=10,
                        help="streaming: flights over the recorded steps")
    parser.add_argument("--out", default="benchmarks/results/bench_latency.json")
    args = parser.parse_args()
    torch.set_num_threads(1)
    arena = make_arena("quadrotor", "dense", 1000)
    experts = {}
    for mode in ("nearest", "all"):
        log = run_episode(make("expert", obstacle_points=mode), arena, 1000)
        experts[mode] = {**stats(log.plan_compute_s), "outcome": log.outcome}
    observations = record_inputs(arena, 1000, args.steps)
    presets = {}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        shipped, _ = load_checkpoint(args.checkpoint)
        paper = PilotPolicy(PolicyConfig.from_variant("pilot", "paper")).eval()
        paper_checkpoint = save_checkpoint(paper, tmp / "paper.safetensors")
        for name, model, path in (("cpu", shipped, Path(args.checkpoint)),
                                  ("paper", paper, paper_checkpoint)):
            timings = student_timings(model, path, observations, tmp, args.rounds)
            flops = encoder_flops(model)
            streaming = timings["onnx_streaming"]["median_ms"]
            floor_ms = 1e3 * flops / (1e9 * timings["gemm_peak_gflops_beside_streaming"])
            weight_bytes = 4 * sum(p.numel() for p in model.parameters())
            bandwidth = weight_read_bandwidth(weight_bytes)
            presets[name] = {
                **timings, "encoder_width": model.config.encoder_width,
                "encoder_last_multiplier": model.config.encoder_last_multiplier,
                "encoder_output_stride": model.config.encoder_output_stride,
                "tcn_channels": model.config.tcn_channels,
                "encoder_gflop_per_frame": flops / 1e9,
                "weights_mb": weight_bytes / 1e6,
                "weight_read_gb_s": bandwidth / 1e9,
                "memory_floor_ms": 1e3 * weight_bytes / bandwidth,
                "floor_ms": floor_ms,
                "streaming_over_floor": streaming / floor_ms,
                "streaming_over_expert_all": streaming / experts["all"]["median_ms"],
                "streaming_over_expert_nearest": streaming / experts["nearest"]["median_ms"]}
    write_result({"benchmark": "latency", "machine": {**machine(), "torch": torch.__version__,
                                                      "threads": 1},
                  "expert": experts,
                  "student": presets}, args.out)


if __name__ == "__main__":
    main()
