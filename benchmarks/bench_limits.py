"""What the limits projection costs per planning step, beside the student's own step.

Flies the shipped student (``--planner`` NAME, default ``pilot``) with the projection
through Dense seeds 1000–1004, recording every projection problem, then times, side by
side and interleaved over ``--rounds`` passes: the projection of each recorded step
(:class:`pilot.planners.limits.DynamicProjection`, fresh, so warm starts are as in flight)
and the whole planning step of the student without and with it (the network on
onnxruntime, 1 thread, plus the frame changes; on the same recorded observations). Medians
over the steps; the share of steps the closed form settles.

    python benchmarks/bench_limits.py [--rounds 5] [--out benchmarks/results/bench_limits.json]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from common import machine, write_result
from pilot.planners import make
from pilot.planners.limits import DynamicProjection, region_box
from pilot.sim import Episode
from pilot.world import make_arena

SEEDS = range(1000, 1005)


def record(name: str) -> list[tuple]:
    """(observation, context, projection inputs) of every step of the flights."""
    planner = make(name)
    steps = []
    original = DynamicProjection.project

    def spy(self, points, position, velocity, acceleration):
        steps[-1][2].append((points.copy(), position.copy(), velocity.copy(),
                             acceleration.copy()))
        return original(self, points, position, velocity, acceleration)

    DynamicProjection.project = spy
    try:
        for seed in SEEDS:
            episode = Episode(make_arena("quadrotor", "dense", seed), seed)
            observation = episode.reset()
            planner.reset(episode.context())
            steps.append((episode.context(), [], []))
            while observation is not None:
                steps[-1][1].append(observation)
                observation = episode.advance(planner.plan(observation))
    finally:
        DynamicProjection.project = original
    return steps


def time_flights(planner, flights) -> list[float]:
    out = []
    for context, observations, _ in flights:
        planner.reset(context)
        for observation in observations:
            started = time.perf_counter()
            planner.plan(observation)
            out.append(time.perf_counter() - started)
    return out


def time_projections(flights, geofence: bool = False) -> tuple[list[float], float]:
    out, closed, total = [], 0, 0
    for context, _, problems in flights:
        box = region_box(context) if geofence else None
        projection = DynamicProjection(context.basis, context.max_speed,
                                       context.max_acceleration, box)
        for problem in problems:
            started = time.perf_counter()
            projection.project(*problem)
            out.append(time.perf_counter() - started)
        closed += projection.closed_form
        total += len(problems)
    return out, closed / max(total, 1)


def median_ms(seconds: list[float]) -> float:
    return float(1e3 * np.median(seconds))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--planner", default="pilot")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", default="benchmarks/results/bench_limits.json")
    args = parser.parse_args()
    flights = record(args.planner)
    raw, limited = make(args.planner, limits=False), make(args.planner)
    fenced = make(args.planner, geofence=True)
    rows = {"projection": [], "projection_geofence": [], "step_without": [], "step_with": [],
            "step_geofence": []}
    for _ in range(args.rounds):  # interleaved, so that each sees the same machine state
        projection, closed_share = time_projections(flights)
        rows["projection"] += projection
        rows["projection_geofence"] += time_projections(flights, geofence=True)[0]
        rows["step_without"] += time_flights(raw, flights)
        rows["step_with"] += time_flights(limited, flights)
        rows["step_geofence"] += time_flights(fenced, flights)
    result = {name: median_ms(values) for name, values in rows.items()}
    write_result({"benchmark": "bench_limits", "machine": machine(), "planner": args.planner,
                  "seeds": list(SEEDS), "steps": sum(len(f[1]) for f in flights),
                  "rounds": args.rounds, "closed_form_share": closed_share,
                  **{f"{k}_median_ms": v for k, v in result.items()},
                  "with_over_without": result["step_with"] / result["step_without"],
                  "geofence_over_with": result["step_geofence"] / result["step_with"]},
                 args.out)


if __name__ == "__main__":
    main()
