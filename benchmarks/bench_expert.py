"""The MPC expert's planning-step time (build + solve) in both ``obstacle_points`` modes.

Flies the expert through the quadrotor Dense arena (seeds 0..N-1) and records, per planning
step, the wall time of ``plan()`` (half-space construction, QP update and OSQP solve, as the
episode log's CT) and OSQP's iteration count; reports medians and p95s side by side.

    python benchmarks/bench_expert.py [--episodes 3] [--out benchmarks/results/bench_expert.json]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import machine, write_result
from pilot.planners import make
from pilot.sim import Episode
from pilot.world import make_arena

MODES = ("nearest", "all")


def bench_mode(mode: str, episodes: int, platform: str, arena_name: str) -> dict:
    times, iterations, outcomes, fallbacks, slots = [], [], [], 0, []
    for seed in range(episodes):
        arena = make_arena(platform, arena_name, seed)
        planner = make("expert", obstacle_points=mode)
        episode = Episode(arena, seed)
        observation = episode.reset()
        planner.reset(episode.context())
        while observation is not None:
            start = time.perf_counter()
            plan = planner.plan(observation, arena)
            times.append(time.perf_counter() - start)
            iterations.append(plan.info["iterations"])
            fallbacks += bool(plan.info.get("fallback"))
            slots.append(planner._qp.ns)  # obstacle rows (one slack each) in the QP
            observation = episode.advance(plan)
        outcomes.append(episode.outcome)
    ms = 1e3 * np.array(times)
    return {"obstacle_points": mode, "platform": platform, "arena": arena_name,
            "episodes": episodes, "plans": len(ms), "outcomes": outcomes,
            "fallbacks": fallbacks, "step_ms_median": float(np.median(ms)),
            "step_ms_p95": float(np.percentile(ms, 95)),
            "osqp_iterations_median": float(np.median(iterations)),
            "osqp_iterations_p95": float(np.percentile(iterations, 95)),
            "obstacle_slots_per_step_median": float(np.median(slots))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--out", default="benchmarks/results/bench_expert.json")
    args = parser.parse_args()
    cases = [bench_mode(mode, args.episodes, "quadrotor", "dense") for mode in MODES]
    nearest, full = cases
    result = {"benchmark": "bench_expert",
              "command": f"python benchmarks/bench_expert.py --episodes {args.episodes}",
              "machine": machine(), "cases": cases,
              "all_over_nearest_median": full["step_ms_median"] / nearest["step_ms_median"]}
    write_result(result, args.out)


if __name__ == "__main__":
    main()
