"""The episode loop's own overhead per planning step (everything but the planner).

Flies a planner that holds a constant velocity command (its own cost is measured and
subtracted) to the time limit in the Dense arena, per platform and vehicle mode, and
reports the loop's wall time per planning step, with the share of the depth render, the
vehicle physics and the SDF collision check measured on the same steps.

    python benchmarks/bench_episode.py [--episodes 3] [--out benchmarks/results/bench_episode.json]
"""

from __future__ import annotations

import argparse
import time
from contextlib import contextmanager

import numpy as np

from common import machine, write_result
from pilot.planners import Plan, Planner
from pilot.sensors import DepthCamera
from pilot.sim import EpisodeConfig, run_episode
from pilot.vehicles.base import Vehicle
from pilot.world import Arena, make_arena

CASES = [("quadrotor", "rigid"), ("quadrotor", "point_mass"), ("fixedwing", None)]


class Hold(Planner):
    """Hovers (quadrotor) or cruises (fixed-wing): a planner that costs next to nothing."""

    name = "hold"

    def plan(self, observation, privileged=None):
        return Plan(velocity_command_w=np.zeros(self.context.basis.dim))


@contextmanager
def timed(cls, method: str, totals: dict, key: str):
    """Accumulate the wall time spent in ``cls.method`` into ``totals[key]``."""
    original = getattr(cls, method)

    def wrapper(*args, **kwargs):
        start = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            totals[key] += time.perf_counter() - start

    setattr(cls, method, wrapper)
    try:
        yield
    finally:
        setattr(cls, method, original)


def bench_case(platform_name: str, mode: str | None, episodes: int) -> dict:
    arena = make_arena(platform_name, "dense", 0)
    config = EpisodeConfig(vehicle={"mode": mode} if mode else {})
    run_episode(Hold(), arena, 0, config=config)  # warm (JIT caches, imports)
    totals = {"render": 0.0, "sdf": 0.0}
    wall, plans, planner_s, physics_steps = 0.0, 0, 0.0, 0
    vehicle_s = 0.0
    for seed in range(episodes):
        stepped: dict[str, float] = {"step": 0.0}
        vehicle_cls = type(config_vehicle(platform_name, config))
        with (timed(DepthCamera, "render", totals, "render"),
              timed(Arena, "sdf", totals, "sdf"),
              timed(vehicle_cls, "step", stepped, "step")):
            start = time.perf_counter()
            log = run_episode(Hold(), arena, seed, config=config)
            wall += time.perf_counter() - start
        vehicle_s += stepped["step"]
        plans += len(log.plan_index)
        planner_s += float(log.plan_compute_s.sum())
        physics_steps += len(log.t) - 1
    per_plan = lambda seconds: 1e3 * seconds / plans  # noqa: E731
    loop_s = wall - planner_s
    return {
        "platform": platform_name, "mode": mode, "episodes": episodes, "plans": plans,
        "physics_steps_per_plan": physics_steps / plans,
        "loop_overhead_ms_per_plan": per_plan(loop_s),
        "render_ms_per_plan": per_plan(totals["render"]),
        "vehicle_physics_ms_per_plan": per_plan(vehicle_s),
        "sdf_ms_per_plan": per_plan(totals["sdf"]),
        "other_ms_per_plan": per_plan(loop_s - totals["render"] - vehicle_s - totals["sdf"]),
        "planner_ms_per_plan": per_plan(planner_s),
        "simulated_s_per_wall_s": physics_steps / config_vehicle(platform_name, config).rate_hz
        / wall,
    }


def config_vehicle(platform_name: str, config: EpisodeConfig) -> Vehicle:
    from pilot.vehicles import make_vehicle

    return make_vehicle(platform_name, **config.vehicle)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--episodes", type=int, default=3)
    parser.add_argument("--out", default="benchmarks/results/bench_episode.json")
    args = parser.parse_args()
    result = {
        "benchmark": "bench_episode",
        "command": f"python benchmarks/bench_episode.py --episodes {args.episodes}",
        "arena": "dense seed 0, 64x112 depth with noise, planner holding a constant command",
        "machine": machine(),
        "cases": [bench_case(p, m, args.episodes) for p, m in CASES],
    }
    write_result(result, args.out)


if __name__ == "__main__":
    main()
