"""Which side of the wall stops the student in the Narrow Gap, and is that the network's?

    python lab/narrow-gap/narrow_gap_sides.py [--seed 5000] [--trials 100] [--workers 2]
        [--checkpoint MODEL.onnx] [--out FILE.json]

Flies the shipped generalist (``pilot``; or ``--checkpoint``) through the Narrow Gap twice
on the same seeds: as it is, and mirrored — each step's depth image flipped left–right,
the heading-frame velocity and goal negated in y, and the network's control points negated
in y again before the limits projection — which is the same network flying the mirror
image of each arena. For every failure it reports the wall that stopped the vehicle (the
first it did not pass), the side of that wall's opening (y of its centre, m) and its
bearing from the camera when the wall came within the camera's 7 m range. A bias of
the network shows as failures on one side as it is and on the other side mirrored; a bias
of the arenas or the simulator would not flip. It also counts, from the arenas alone, the
first walls whose opening is at y < 0 (the base rate of the sides). Writes
``lab/narrow-gap/results/narrow_gap_sides.json`` (or ``--out``).
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from pilot.geometry.bezier import PiecewiseBezier
from pilot.planners import Plan, make
from pilot.planners.student import FLIP_Y, StudentPlanner
from pilot.sensors.depth import PLATFORM_RANGE_M
from pilot.sim.episode import run_episode
from pilot.world import make_arena

RANGE_M = PLATFORM_RANGE_M["quadrotor"]  # the depth camera's range
HALF_FOV_DEG = 45.0  # half its horizontal field of view (about 90°)


class Mirrored(StudentPlanner):
    """The shipped student on mirrored inputs, its output mirrored back (control points)."""

    def plan(self, observation, privileged=None) -> Plan:
        output = self.network.step(observation.depth_m[-1][:, ::-1].copy(),
                                   observation.velocity_h * FLIP_Y,
                                   observation.goal_h * FLIP_Y) * FLIP_Y
        points = output @ observation.rotation_wh.T + observation.position_w
        info = {}
        points = self._project(points, observation, info)
        return Plan(trajectory=PiecewiseBezier(points, self.context.basis.segment_duration),
                    info=info)


def blocking_opening(seed: int, max_x: float) -> tuple[int, float, float]:
    """(index of the first wall not passed, y of its opening's centre, its x)."""
    arena = make_arena("quadrotor", "narrow_gap", seed)
    walls: dict[float, list] = {}
    for box in arena.obstacles:
        walls.setdefault(round(float(box.center[0]), 3), []).append(box)
    stations = sorted(walls)
    index = min(sum(max_x > x + 0.2 for x in stations), len(stations) - 1)
    spans = [(b.center[1] - b.size[1] / 2, b.center[1] + b.size[1] / 2)
             for b in walls[stations[index]]]
    left = max(hi for lo, hi in spans if lo < arena.bounds.y[0])
    right = min(lo for lo, hi in spans if hi > arena.bounds.y[1])
    return index, (left + right) / 2, stations[index]


def fly(job: tuple[int, bool, str | None]) -> dict:
    seed, mirrored, checkpoint = job
    planner = Mirrored(checkpoint) if mirrored else make("pilot", checkpoint=checkpoint)
    log = run_episode(planner, make_arena("quadrotor", "narrow_gap", seed), seed)
    row = {"seed": seed, "mirrored": mirrored, "outcome": log.outcome}
    if log.outcome != "success":
        wall, y, x = blocking_opening(seed, float(log.position[:, 0].max()))
        i = int(np.argmax(x - log.position[:, 0] < RANGE_M))  # the wall comes within range
        bearing = np.degrees(np.arctan2(y - log.position[i, 1], x - log.position[i, 0]))
        off_axis = (bearing - np.degrees(log.yaw[i]) + 180.0) % 360.0 - 180.0
        row["wall"], row["opening_y_m"] = wall, round(float(y), 3)
        row["opening_off_axis_deg"] = round(float(off_axis), 1)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=5000)
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--checkpoint", help="an .onnx student (default: the shipped pilot)")
    parser.add_argument("--out", default="lab/narrow-gap/results/narrow_gap_sides.json")
    args = parser.parse_args()
    jobs = [(s, m, args.checkpoint) for m in (False, True)
            for s in range(args.seed, args.seed + args.trials)]
    with ProcessPoolExecutor(args.workers) as pool:
        rows = list(pool.map(fly, jobs))
    summary = {}
    for mirrored in (False, True):
        mine = [r for r in rows if r["mirrored"] == mirrored]
        failed = [r for r in mine if r["outcome"] != "success"]
        summary["mirrored" if mirrored else "as_is"] = {
            "sr": 100.0 * (len(mine) - len(failed)) / len(mine),
            "failures": len(failed),
            "at_the_first_wall": sum(r["wall"] == 0 for r in failed),
            "opening_at_negative_y": sum(r["opening_y_m"] < 0 for r in failed),
            "opening_at_positive_y": sum(r["opening_y_m"] > 0 for r in failed),
            "opening_in_view_at_range": sum(abs(r["opening_off_axis_deg"]) <= HALF_FOV_DEG
                                            for r in failed)}
    # the arenas alone: how many first walls have their opening on each side
    first_y = [blocking_opening(s, -np.inf)[1] for s in range(args.seed, args.seed + args.trials)]
    summary["first_wall_opening_at_negative_y"] = sum(bool(y < 0) for y in first_y)
    result = {"script": "narrow_gap_sides", "checkpoint": args.checkpoint or "shipped pilot",
              "seed": args.seed, "trials": args.trials,
              "summary": summary, "trials_rows": rows}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
