"""Narrow Gap outcomes by the side of the first wall's opening, from a finished evaluation.

    python lab/narrow-gap/first_opening_sides.py EVAL_DIR [EVAL_DIR ...] [--out FILE.json]

``EVAL_DIR`` is a ``pilot evaluate --arena narrow_gap --out`` directory (its
``trials.jsonl``). Each trial's arena is rebuilt from its seed and its first wall's opening
(the wall nearest the start, :func:`pilot.world.arenas.wall_openings`) is put in one of six
bins of its centre's y (m, world; the openings are drawn y ~ U[-5, 5]); for each bin it
counts the trials and their successes. A student with a side bias fails mostly in the bins
on one side. Prints one line per directory; with ``--out`` also writes the counts as JSON,
keyed by the directory's last two names.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from pilot.world import make_arena
from pilot.world.arenas import wall_openings

EDGES_M = (-5.0, -3.0, -1.5, 0.0, 1.5, 3.0, 5.0)  # bins of the first opening's y (m)


def sides(eval_dir: Path) -> dict:
    """{"trials": [per bin], "successes": [per bin], "edges_m": EDGES_M} of one evaluation."""
    rows = [json.loads(line) for line in (eval_dir / "trials.jsonl").read_text().splitlines()]
    trials, successes = np.zeros(len(EDGES_M) - 1, int), np.zeros(len(EDGES_M) - 1, int)
    for row in rows:
        openings = wall_openings(make_arena("quadrotor", "narrow_gap", row["seed"]))
        y = openings[np.argmin(openings[:, 0]), 1]
        i = int(np.clip(np.searchsorted(EDGES_M, y) - 1, 0, len(trials) - 1))
        trials[i] += 1
        successes[i] += row["outcome"] == "success"
    return {"edges_m": list(EDGES_M), "trials": trials.tolist(), "successes": successes.tolist()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dirs", type=Path, nargs="+")
    parser.add_argument("--out", type=Path)
    args = parser.parse_args()
    result = {}
    for d in args.dirs:
        result[f"{d.parent.name}/{d.name}"] = counts = sides(d)  # NAME/quadrotor_narrow_gap
        cells = ", ".join(f"[{lo:g}, {hi:g}): {s}/{n}" for lo, hi, s, n in zip(
            EDGES_M[:-1], EDGES_M[1:], counts["successes"], counts["trials"], strict=True))
        print(f"{d}: successes / trials by the first opening's y (m): {cells}")
    if args.out:
        args.out.write_text(json.dumps(result, indent=1) + "\n")


if __name__ == "__main__":
    main()
