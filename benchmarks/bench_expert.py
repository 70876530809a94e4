"""The MPC expert's planning-step time (build + solve) in both ``obstacle_points`` modes.

Flies the expert through the quadrotor Dense arena (seeds 1000 … 1000 + N − 1, the first
trials of ``pilot evaluate`` and ``pilot paper``) and records, per planning step, the wall
time of ``plan()`` (half-space construction, QP update and OSQP solve, as the episode log's
CT) and OSQP's iteration count; reports medians and p95s side by side. A
third case flies the ``all`` mode with the slot capacity it had before exact sizing
(:func:`pilot.expert.mpc.slot_capacity` replaced by 30 % + 8 slots of headroom), the cases
interleaved episode by episode; ``all_over_before_wall`` is their ratio of planning time.

    python benchmarks/bench_expert.py [--episodes 3] [--out benchmarks/results/bench_expert.json]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import machine, write_result
from pilot.expert import mpc
from pilot.planners import make
from pilot.sim import Episode
from pilot.world import make_arena

#: (label, obstacle_points, the all mode's slot capacity): the third case is the capacity
#: before exact sizing (30 % + 8 slots of headroom), flown beside it
CASES = (("nearest", "nearest", None), ("all", "all", None),
         ("all, 30 % + 8 slots of headroom (before)", "all",
          lambda counts: np.ceil(1.3 * counts).astype(int) + 8))


def fly(mode: str, seed: int, platform: str, arena_name: str) -> dict:
    """One episode: per-step times (s), OSQP iterations, obstacle rows, QP builds."""
    arena = make_arena(platform, arena_name, seed)
    planner = make("expert", obstacle_points=mode)
    episode = Episode(arena, seed)
    observation = episode.reset()
    planner.reset(episode.context())
    out = {"times": [], "iterations": [], "slots": [], "fallbacks": 0, "builds": 0}
    qp = None
    while observation is not None:
        start = time.perf_counter()
        plan = planner.plan(observation, arena)
        out["times"].append(time.perf_counter() - start)
        out["iterations"].append(plan.info["iterations"])
        out["fallbacks"] += bool(plan.info.get("fallback"))
        out["slots"].append(planner._qp.ns)  # obstacle rows (one slack each) in the QP
        out["builds"] += planner._qp is not qp
        qp = planner._qp
        observation = episode.advance(plan)
    out["outcome"] = episode.outcome
    return out


def bench(episodes: int, platform: str, arena_name: str) -> list[dict]:
    """Every case, the cases interleaved episode by episode (drift hits each alike)."""
    runs = {label: [] for label, _, _ in CASES}
    default = mpc.slot_capacity
    for seed in range(1000, 1000 + episodes):
        for label, mode, capacity in CASES:
            mpc.slot_capacity = default if capacity is None else capacity
            try:
                runs[label].append(fly(mode, seed, platform, arena_name))
            finally:
                mpc.slot_capacity = default
    cases = []
    for label, mode, _ in CASES:
        flown = runs[label]
        ms = 1e3 * np.concatenate([r["times"] for r in flown])
        iterations = np.concatenate([r["iterations"] for r in flown])
        cases.append({
            "obstacle_points": mode, "case": label, "platform": platform,
            "arena": arena_name, "episodes": episodes, "plans": len(ms),
            "outcomes": [r["outcome"] for r in flown],
            "fallbacks": sum(r["fallbacks"] for r in flown),
            "qp_builds": sum(r["builds"] for r in flown),
            "step_ms_median": float(np.median(ms)), "step_ms_p95": float(np.percentile(ms, 95)),
            "wall_s": float(ms.sum() / 1e3),
            "osqp_iterations_median": float(np.median(iterations)),
            "osqp_iterations_p95": float(np.percentile(iterations, 95)),
            "obstacle_slots_per_step_median": float(np.median(
                np.concatenate([r["slots"] for r in flown])))})
    return cases


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--out", default="benchmarks/results/bench_expert.json")
    args = parser.parse_args()
    cases = bench(args.episodes, "quadrotor", "dense")
    nearest, full, before = cases
    result = {"benchmark": "bench_expert",
              "command": f"python benchmarks/bench_expert.py --episodes {args.episodes}",
              "machine": machine(), "cases": cases,
              "all_over_nearest_median": full["step_ms_median"] / nearest["step_ms_median"],
              "all_over_before_wall": full["wall_s"] / before["wall_s"]}
    write_result(result, args.out)


if __name__ == "__main__":
    main()
