"""Collection throughput: episodes per minute and steps per second of ``pilot collect``
with 1 and 2 workers on the quadrotor training arena, the time shares of the expert, the
depth renderer and the physics (vehicle, SDF check, log), and the store's bytes per step.

The same episodes (seeds 0 … N−1) are collected once per worker count into fresh stores,
side by side in one run.

    python benchmarks/bench_collect.py [--episodes 20] [--out benchmarks/results/bench_collect.json]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from common import machine, write_result
from pilot.rollout import CollectConfig, collect


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=20)
    parser.add_argument("--platform", default="quadrotor")
    parser.add_argument("--out", default="benchmarks/results/bench_collect.json")
    args = parser.parse_args()
    runs = {}
    with tempfile.TemporaryDirectory() as tmp:
        for workers in (1, 2):
            out = Path(tmp) / f"w{workers}.zarr"
            config = CollectConfig(platform=args.platform, episodes=args.episodes,
                                   workers=workers, out=str(out), progress=False)
            started = time.perf_counter()
            result = collect(config)
            wall = time.perf_counter() - started
            busy = result.expert_s + result.render_s + result.physics_s
            info = result.store.info()
            runs[f"workers_{workers}"] = {
                "wall_s": wall, "episodes": result.collected, "steps": result.steps,
                "episodes_per_min": 60 * result.collected / wall,
                "steps_per_s": result.steps / wall,
                "share_expert": result.expert_s / busy, "share_render": result.render_s / busy,
                "share_physics": result.physics_s / busy,
                "ms_per_step": {"expert": 1e3 * result.expert_s / result.steps,
                                "render": 1e3 * result.render_s / result.steps,
                                "physics": 1e3 * result.physics_s / result.steps},
                "bytes_per_step": info["bytes_per_step"],
                "success_share": info["success_share"]}
    speedup = runs["workers_2"]["steps_per_s"] / runs["workers_1"]["steps_per_s"]
    write_result({"benchmark": "collect", "platform": args.platform, "arena": "train",
                  "machine": machine(), "runs": runs, "speedup_2_over_1": speedup}, args.out)


if __name__ == "__main__":
    main()
