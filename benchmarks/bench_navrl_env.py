"""The NavRL-style training env's speed: env steps per second, alone and in the training loop.

Three cases, one process, one numba thread:

- ``single``: :class:`~pilot.sim.navrl_env.NavRLEnv`, one scene at a time (the reference);
- ``vector``: :class:`~pilot.sim.navrl_vector.NavRLVectorEnv`, ``--scenes`` scenes stepped
  together;
- ``train``: ``pilot train-rl``'s whole loop (the batched scenes, the policy's samples and
  PPO's epochs) at its defaults, ``--rollouts`` rollouts, and again at each of ``--epochs``,
  each in a fresh process (as ``pilot train-rl`` runs: after the env cases in the same
  process its update ran 30 % slower); steps per second over the rollouts after the first,
  from the run's own split of its wall time (``history.jsonl``: ``collect_s``,
  ``update_s``), the held-out flights left out.

The env cases fly random actions (a seeded uniform draw in [0, 1]³, roughly what an
untrained Beta policy samples) in the varied training scenes, episodes reset as they end
(resets included).

    python benchmarks/bench_navrl_env.py [--steps 3000] [--scenes 64] [--rollouts 6]
        [--epochs 2] [--out benchmarks/results/bench_navrl_env.json]
"""

from __future__ import annotations

import argparse
import json
import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")

import multiprocessing
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, replace
from pathlib import Path

import numpy as np

from common import machine, stats, write_result
from pilot.sim.navrl_env import NavRLEnv
from pilot.sim.navrl_vector import NavRLVectorEnv


def single(steps: int) -> dict:
    env, rng = NavRLEnv(), np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(20):  # compile and warm up
        env.step(rng.random(3))
    env.reset(seed=1)
    times, episodes = [], 0
    started = time.perf_counter()
    for _ in range(steps):
        t = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(rng.random(3))
        times.append(time.perf_counter() - t)
        if terminated or truncated:
            env.reset()
            episodes += 1
    wall = time.perf_counter() - started
    return {"steps": steps, "episodes_ended": episodes, "wall_s": wall,
            "steps_per_s": steps / wall, "step": stats(times),
            "note": "resets included in wall_s, not in step"}


def vector(steps: int, scenes: int) -> dict:
    env, rng = NavRLVectorEnv(scenes), np.random.default_rng(0)
    env.reset(seed=0)
    for _ in range(5):  # compile and warm up
        env.step(rng.random((scenes, 3)))
    batches, episodes = -(-steps // scenes), 0
    started = time.perf_counter()
    for _ in range(batches):
        _, _, terminated, truncated, _ = env.step(rng.random((scenes, 3)))
        episodes += int(np.sum(terminated | truncated))
    wall = time.perf_counter() - started
    return {"scenes": scenes, "steps": batches * scenes, "episodes_ended": episodes,
            "wall_s": wall, "steps_per_s": batches * scenes / wall}


def train(rollouts: int, **settings) -> dict:
    from pilot.rollout.train_rl import RLConfig, train_rl

    with tempfile.TemporaryDirectory() as tmp:
        base = RLConfig(out=str(Path(tmp) / "run"), **settings)
        per_rollout = base.envs * base.n_steps
        config = replace(base, total_steps=rollouts * per_rollout,
                         eval_every_steps=per_rollout, eval_episodes=1)
        train_rl(config, progress=False)
        history = [json.loads(line) for line in
                   (Path(tmp) / "run" / "history.jsonl").read_text().splitlines()]
    first, last = history[0], history[-1]
    collect, update = (last[k] - first[k] for k in ("collect_s", "update_s"))
    steps = last["steps"] - first["steps"]
    return {"settings": {k: v for k, v in asdict(config).items() if k != "out"},
            "rollouts_timed": len(history) - 1, "steps": steps, "collect_s": collect,
            "update_s": update, "steps_per_s": steps / (collect + update),
            "collect_steps_per_s": steps / collect, "update_steps_per_s": steps / update}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=3000)
    parser.add_argument("--scenes", type=int, default=64)
    parser.add_argument("--rollouts", type=int, default=6)
    parser.add_argument("--epochs", type=int, nargs="*", default=[2])
    parser.add_argument("--out", default="benchmarks/results/bench_navrl_env.json")
    args = parser.parse_args()
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"),
                             max_tasks_per_child=1) as pool:
        runs = [pool.submit(train, args.rollouts, **settings).result()
                for settings in ({}, *({"epochs": e} for e in args.epochs))]
    result = {"machine": machine(), "single": single(args.steps),
              "vector": vector(20 * args.steps, args.scenes), "train": runs}
    result["vector_over_single"] = result["vector"]["steps_per_s"] / \
        result["single"]["steps_per_s"]
    write_result(result, args.out)


if __name__ == "__main__":
    main()
