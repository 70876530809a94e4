"""The honest compute comparison: every planner's step, side by side on one flight.

The ``ego`` planner flies one trial (Dense, seed 1001 by default: the first Dense seed it
flies to the goal, so the flight has every phase); each of its steps is
timed by the episode loop (map update included) with its breakdown (map / A* / optimise /
re-time). That flight's recorded observations are then handed, step by step, to (a) the
shipped student's streaming runtime on onnxruntime (:class:`pilot.deploy.Runtime`, one
frame encoded per step; what it is handed is what an onboard loop hands it), (b) the
expert with ``obstacle_points=nearest`` (our default) and (c) ``all`` (the paper's
formulation), each with the arena it needs, and (d) the ``navrl`` planner (its own map from
the same observations, rays, policy on onnxruntime, shield). All on one thread, in one run,
so the ratios compare one machine state; medians and p95 over the steps.

    python benchmarks/bench_baselines.py [--arena dense] [--seed 1001]
        [--out benchmarks/results/bench_baselines.json]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import machine, stats, write_result
from pilot.deploy import Runtime
from pilot.models import SHIPPED_ONNX
from pilot.planners import make
from pilot.sim import Episode
from pilot.world import make_arena


def step_stats(seconds) -> dict:
    """:func:`common.stats` and the mean (ms)."""
    return {**stats(seconds), "mean_ms": 1e3 * float(np.mean(seconds))}


def fly_ego(arena, seed: int):
    """The ego planner's own flight: its observations, step times and breakdowns."""
    episode = Episode(arena, seed)
    observation = episode.reset()
    planner = make("ego")
    planner.reset(episode.context())
    observations, steps, parts = [], [], {k: [] for k in ("map_s", "search_s", "optimize_s",
                                                          "retime_s")}
    while observation is not None:
        observations.append(observation)
        started = time.perf_counter()
        plan = planner.plan(observation)
        steps.append(time.perf_counter() - started)
        for key in parts:
            parts[key].append(plan.info[key])
        observation = episode.advance(plan)
    return observations, steps, parts, episode.outcome, dict(episode.log.events)


def replay_expert(arena, seed: int, observations, mode: str) -> list[float]:
    episode = Episode(arena, seed)
    episode.reset()
    expert = make("expert", obstacle_points=mode)
    expert.reset(episode.context())
    times = []
    for observation in observations:
        started = time.perf_counter()
        expert.plan(observation, arena)
        times.append(time.perf_counter() - started)
    return times


def replay_navrl(arena, seed: int, observations) -> tuple[list[float], dict]:
    """The shipped navrl planner's steps on the recorded observations, and its parts."""
    episode = Episode(arena, seed)
    episode.reset()
    planner = make("navrl")
    planner.reset(episode.context())
    times, parts = [], {k: [] for k in ("map_s", "rays_s", "policy_s", "shield_s")}
    for observation in observations:
        started = time.perf_counter()
        plan = planner.plan(observation)
        times.append(time.perf_counter() - started)
        for key in parts:
            parts[key].append(plan.info[key])
    return times, parts


def replay_student(observations) -> list[float]:
    runtime = Runtime(SHIPPED_ONNX)
    inputs = [(o.depth_m[-1], o.velocity_h, o.goal_h) for o in observations]
    for step_inputs in inputs[:5]:  # warm up
        runtime.step(*step_inputs)
    runtime.reset()
    times = []
    for step_inputs in inputs:
        started = time.perf_counter()
        runtime.step(*step_inputs)
        times.append(time.perf_counter() - started)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arena", default="dense")
    parser.add_argument("--seed", type=int, default=1001)
    parser.add_argument("--out", default="benchmarks/results/bench_baselines.json")
    args = parser.parse_args()
    arena = make_arena("quadrotor", args.arena, args.seed)
    fly_ego(make_arena("quadrotor", "sparse", 1), 1)  # compile the numba kernels first
    observations, ego_steps, parts, outcome, events = fly_ego(arena, args.seed)
    student = replay_student(observations)
    nearest = replay_expert(arena, args.seed, observations, "nearest")
    every = replay_expert(arena, args.seed, observations, "all")
    replay_navrl(arena, args.seed, observations[:5])  # compile the ray march first
    navrl, navrl_parts = replay_navrl(arena, args.seed, observations)
    planners = {"student_streaming_onnx": step_stats(student), "ego": step_stats(ego_steps),
                "navrl": step_stats(navrl),
                "expert_nearest": step_stats(nearest), "expert_all": step_stats(every)}
    median = {k: v["median_ms"] for k, v in planners.items()}
    result = {
        "machine": machine(), "arena": args.arena, "seed": args.seed,
        "flight": {"planner": "ego", "outcome": outcome, "steps": len(observations),
                   "events": events},
        "planners": planners,
        "ego_breakdown": {k.removesuffix("_s"): step_stats(v) for k, v in parts.items()},
        "navrl_breakdown": {k.removesuffix("_s"): step_stats(v) for k, v in navrl_parts.items()},
        "ratios_of_medians": {
            "ego_over_student": median["ego"] / median["student_streaming_onnx"],
            "navrl_over_student": median["navrl"] / median["student_streaming_onnx"],
            "expert_nearest_over_student": median["expert_nearest"]
            / median["student_streaming_onnx"],
            "expert_all_over_student": median["expert_all"] / median["student_streaming_onnx"],
            "expert_all_over_ego": median["expert_all"] / median["ego"]},
        "note": "ego: Python + numba (the paper's EGO-Planner is C++: 5.4-6.4 ms); one "
                "thread each; the student, the experts and navrl replay the ego flight's "
                "observations"}
    write_result(result, args.out)


if __name__ == "__main__":
    main()
