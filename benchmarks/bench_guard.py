"""What the student's depth guard costs per planning step.

Flies the shipped student with ``guard=true`` through Dense and Narrow Gap seeds 1000–1004,
recording every observation, then times, side by side and interleaved over ``--rounds``
passes on those observations: the whole planning step of the student with the limits
projection alone (``guard=false``) and with the guard, and, within the latter, the guard's own
work (:meth:`pilot.planners.guard.DepthGuard.apply`: the frame's points into the world,
the clearance check and any repair or brake). Medians and p95 over the steps; the share of
steps the guard repaired or braked in the recorded flights.

    python benchmarks/bench_guard.py [--rounds 5] [--out benchmarks/results/bench_guard.json]
"""

from __future__ import annotations

import argparse
import time

from common import machine, stats, write_result
from pilot.planners import make
from pilot.planners.guard import DepthGuard
from pilot.sim import Episode
from pilot.world import make_arena

ARENAS = ("dense", "narrow_gap")
SEEDS = range(1000, 1005)


def record(name: str) -> tuple[list[tuple], dict[str, int]]:
    """(context, observations) of every guarded flight, and the guard's event counts."""
    planner = make(name, guard=True)
    flights, events = [], {}
    for arena in ARENAS:
        for seed in SEEDS:
            episode = Episode(make_arena("quadrotor", arena, seed), seed)
            observation = episode.reset()
            planner.reset(episode.context())
            flights.append((episode.context(), []))
            while observation is not None:
                flights[-1][1].append(observation)
                plan = planner.plan(observation)
                for event in plan.info.get("events", ()):
                    events[event] = events.get(event, 0) + 1
                observation = episode.advance(plan)
    return flights, events


def time_flights(planner, flights, guard_times: list[float] | None = None) -> list[float]:
    """Per-step wall times (s) of ``planner`` on the recorded observations; with
    ``guard_times``, the guard's own time of each step is appended to it."""
    original = DepthGuard.apply

    def timed(self, *args):
        started = time.perf_counter()
        result = original(self, *args)
        guard_times.append(time.perf_counter() - started)
        return result

    out = []
    if guard_times is not None:
        DepthGuard.apply = timed
    try:
        for context, observations in flights:
            planner.reset(context)
            for observation in observations:
                started = time.perf_counter()
                planner.plan(observation)
                out.append(time.perf_counter() - started)
    finally:
        DepthGuard.apply = original
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--planner", default="pilot")
    parser.add_argument("--rounds", type=int, default=5)
    parser.add_argument("--out", default="benchmarks/results/bench_guard.json")
    args = parser.parse_args()
    flights, events = record(args.planner)
    plain, guarded = make(args.planner, guard=False), make(args.planner, guard=True)
    rows: dict[str, list[float]] = {"step_without": [], "step_with": [], "guard": []}
    for _ in range(args.rounds):  # interleaved, so that each sees the same machine state
        rows["step_without"] += time_flights(plain, flights)
        rows["step_with"] += time_flights(guarded, flights, rows["guard"])
    result = {name: stats(values) for name, values in rows.items()}
    steps = sum(len(f[1]) for f in flights)
    write_result({"benchmark": "bench_guard", "machine": machine(), "planner": args.planner,
                  "arenas": list(ARENAS), "seeds": list(SEEDS), "steps": steps,
                  "rounds": args.rounds,
                  "event_share": {k: v / steps for k, v in sorted(events.items())},
                  **{f"{k}_median_ms": v["median_ms"] for k, v in result.items()},
                  **{f"{k}_p95_ms": v["p95_ms"] for k, v in result.items()},
                  "added_median_ms": result["step_with"]["median_ms"]
                  - result["step_without"]["median_ms"]},
                 args.out)


if __name__ == "__main__":
    main()
