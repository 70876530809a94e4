"""The NavRL-style training env's speed: env steps per second in one process.

Random actions (a seeded uniform draw in [0, 1]³, roughly what an untrained Beta policy
samples) in the varied training scenes, episodes reset as they end. One process, one numba
thread; ``pilot train-rl`` runs 8 such envs on the machine's cores, and its own throughput
(policy inference and PPO updates included) is in the shipped model's JSON.

    python benchmarks/bench_navrl_env.py [--steps 3000]
        [--out benchmarks/results/bench_navrl_env.json]
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import time

import numpy as np

from common import machine, stats, write_result
from pilot.sim.navrl_env import NavRLEnv


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--out", default="benchmarks/results/bench_navrl_env.json")
    args = parser.parse_args()
    env, rng = NavRLEnv(), np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(20):  # compile and warm up
        env.step(rng.random(3))
    env.reset(seed=1)
    times, episodes = [], 0
    started = time.perf_counter()
    for _ in range(args.steps):
        t = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(rng.random(3))
        times.append(time.perf_counter() - t)
        if terminated or truncated:
            env.reset()
            episodes += 1
    wall = time.perf_counter() - started
    write_result({"machine": machine(), "steps": args.steps, "episodes_ended": episodes,
                  "wall_s": wall, "steps_per_s": args.steps / wall, "step": stats(times),
                  "note": "one process, resets included in wall_s, not in step"}, args.out)


if __name__ == "__main__":
    main()
