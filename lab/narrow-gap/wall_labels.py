"""Do the expert's labels at a wall point to an opening the camera cannot see?

    python lab/narrow-gap/wall_labels.py STORE.zarr [STORE.zarr ...] [--out FILE.json]

For every recorded step of the quadrotor stores given (expert demonstrations, ``pilot
collect``, or DAgger rounds, ``pilot dagger``) whose vehicle is 0.5–3 m before a wall, it
finds that wall's opening nearest in y and asks two things: is the opening's centre inside
the depth camera's horizontal field of view (±45° of the heading), and does the expert's
label — its plan's last control point, heading frame — turn toward that opening's side
(where the opening is more than 0.5 m to one side). A label that follows the opening when
the camera does not show it carries information the student cannot have from its newest
frame. It also counts the labels that climb or dive (end more than 0.5 m above or below the
vehicle): over a wall whose top the camera has not shown. Steps are counted per store and,
for a DAgger store, per round (its episodes in order, ``episodes`` per round as its config
says). Writes
``lab/narrow-gap/results/wall_labels.json`` (or ``--out``).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from pilot.data.store import DemoStore
from pilot.world import make_arena
from pilot.world.arenas import WALL_THICKNESS_M, wall_openings

HALF_FOV_RAD = math.radians(45.0)  # the camera's horizontal half field of view (about 90°)
NEAR_M = (0.5, 3.0)  # distance before the wall's face
SIDE_M = 0.5  # an opening this far to one side or more has a side
VERTICAL_M = 0.5  # a label ending this far above (below) the vehicle climbs (dives)


def walls_of(arena) -> list[tuple[float, list[float]]]:
    """[(x of the wall's near face, [y of each opening's centre])], by x (m, world)."""
    walls: dict[float, list[float]] = {}
    for x, y, *_ in wall_openings(arena):
        walls.setdefault(x - WALL_THICKNESS_M / 2, []).append(y)
    return sorted(walls.items())


def count(store_path: str) -> dict:
    store = DemoStore(store_path)
    arena_name = store.config["arena"]
    per_round = int(store.config.get("episodes", 0)) if "beta" in store.config else 0
    ends = store.episode_ends()
    seeds = store.read("episode_seed")
    position, goal_h = store.read("position_w"), store.read("goal_h")
    label = store.read("control_points_h")[:, -1, -1]  # the plan's end, heading frame (m)
    groups: dict[str, dict[str, int]] = {}
    start = 0
    for episode, (end, seed) in enumerate(zip(ends, seeds, strict=True)):
        arena = make_arena("quadrotor", arena_name, int(seed))
        walls = walls_of(arena)
        key = f"round {episode // per_round + 1}" if per_round else "demonstrations"
        tally = groups.setdefault(key, {"steps": 0, "near_wall": 0, "unseen": 0,
                                        "unseen_sided": 0, "unseen_toward": 0,
                                        "seen_sided": 0, "seen_toward": 0,
                                        "climb": 0, "dive": 0})
        for t in range(start, int(end)):
            tally["steps"] += 1
            p = position[t]
            ahead = [(x, ys) for x, ys in walls if NEAR_M[0] < x - p[0] < NEAR_M[1] and ys]
            if not ahead:
                continue
            x, ys = ahead[0]
            y = min(ys, key=lambda yy: abs(yy - p[1]))
            # heading yaw: the goal's bearing in the world less its bearing in the heading frame
            g = arena.goal - p
            yaw = math.atan2(g[1], g[0]) - math.atan2(goal_h[t, 1], goal_h[t, 0])
            dx, dy = x - p[0], y - p[1]
            side_h = -math.sin(yaw) * dx + math.cos(yaw) * dy  # the opening's y, heading frame
            bearing = (math.atan2(dy, dx) - yaw + math.pi) % (2 * math.pi) - math.pi
            seen = abs(bearing) <= HALF_FOV_RAD
            tally["near_wall"] += 1
            tally["unseen"] += not seen
            tally["climb"] += bool(label[t, 2] > VERTICAL_M)
            tally["dive"] += bool(label[t, 2] < -VERTICAL_M)
            if abs(side_h) > SIDE_M:
                which = "seen" if seen else "unseen"
                tally[f"{which}_sided"] += 1
                tally[f"{which}_toward"] += bool(np.sign(label[t, 1]) == np.sign(side_h))
        start = int(end)
    return groups


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stores", nargs="+")
    parser.add_argument("--out", default="lab/narrow-gap/results/wall_labels.json")
    args = parser.parse_args()
    result = {"script": "wall_labels", "near_wall_m": NEAR_M, "half_fov_deg": 45.0,
              "side_m": SIDE_M, "vertical_m": VERTICAL_M,
              "stores": {s: count(s) for s in args.stores}}
    Path(args.out).write_text(json.dumps(result, indent=1) + "\n")
    for store, groups in result["stores"].items():
        for key, n in groups.items():
            print(f"{store} {key}: {n['near_wall']} of {n['steps']} steps near a wall, "
                  f"{n['unseen']} with the opening out of view; label toward the opening: "
                  f"unseen {n['unseen_toward']}/{n['unseen_sided']}, "
                  f"seen {n['seen_toward']}/{n['seen_sided']}; climb {n['climb']}, "
                  f"dive {n['dive']}")


if __name__ == "__main__":
    main()
