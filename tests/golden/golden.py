"""The regression guard: a small golden set that a change moving every table cannot pass.

A test helper, not part of the package: it lives beside the files it records.

``tests/golden/golden.json`` holds:

- ``arenas``: the sha256 of the JSON of a few named arenas (both platforms, several seeds);
- ``expert_plan``: the expert's control points (m, world) from the first state of
  quadrotor Dense, seed 1000;
- ``student_plans``: the shipped ``pilot`` student's control points (onnxruntime) on a
  recorded observation sequence, ``tests/golden/observations.npz`` (12 planning steps of
  the expert's flight in that arena: the newest depth frame, the body-frame velocity,
  acceleration and goal, time, position and attitude at each step);
- ``summary``: a 4-trial ``pilot evaluate`` of the shipped student in quadrotor Dense from
  seed 1000 (outcomes, SR, D2NO, TL, THS, TCS, the limit shares: everything but the CT,
  which is wall time). Closed-loop flights replay bit for bit on one machine, not across
  CPU models (numpy's vectorised maths differs in the last bit, and a flight amplifies it:
  D2NO 0.5243 against 0.5224 m between the AMD and the Intel VM), so the test compares the
  outcomes exactly and the metrics to 2 %.

``python tests/golden/golden.py --update`` re-records all of it (the observations only when
they are missing or with ``--observations``); ``tests/eval/test_golden.py`` compares. A
deliberate change that moves them is one command and a diff in review.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pilot.planners.base import Observation

GOLDEN_DIR = Path(__file__).resolve().parent
ARENAS = (("quadrotor", "sparse", 1000), ("quadrotor", "dense", 1000),
          ("quadrotor", "dense", 1001), ("quadrotor", "tilted", 1000),
          ("quadrotor", "cube", 1000), ("quadrotor", "narrow_gap", 1000),
          ("quadrotor", "train", 0), ("fixedwing", "dense", 1000))
ARENA, SEED, STEPS = "dense", 1000, 12
SUMMARY_KEYS = ("sr", "d2no", "tl", "ths_mean", "ths_var", "tcs_mean", "tcs_var",
                "over_speed_pct", "over_accel_pct", "outcomes")


def _rounded(value: Any, decimals: int = 9) -> Any:
    """``value`` (JSON-like) with every float rounded to ``decimals`` places."""
    if isinstance(value, float):
        return round(value, decimals)
    if isinstance(value, dict):
        return {k: _rounded(v, decimals) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_rounded(v, decimals) for v in value]
    return value


def arena_hashes() -> dict[str, str]:
    """sha256 of each golden arena's JSON, its numbers rounded to 1e-9 (m, rad): numpy's
    vectorised maths differs in the last bit between CPUs (AVX-512 against AVX2 builds of
    ``arctan2``, measured on this project's Intel and AMD VMs), which is not a change."""
    from pilot.world import make_arena

    out = {}
    for platform, name, seed in ARENAS:
        arena = _rounded(make_arena(platform, name, seed).to_dict())
        text = json.dumps(arena, sort_keys=True)
        out[f"{platform}/{name}/{seed}"] = hashlib.sha256(text.encode()).hexdigest()
    return out


def expert_plan() -> list:
    from pilot.planners import make
    from pilot.sim.episode import Episode
    from pilot.world import make_arena

    arena = make_arena("quadrotor", ARENA, SEED)
    episode = Episode(arena, SEED, "quadrotor")
    observation = episode.reset()
    expert = make("expert")
    expert.reset(episode.context())
    return expert.plan(observation, arena).trajectory.control_points.tolist()


def record_observations(path: Path) -> Path:
    """Fly the expert STEPS planning steps and keep what the student would see."""
    from pilot.planners import make
    from pilot.sim.episode import Episode
    from pilot.world import make_arena

    arena = make_arena("quadrotor", ARENA, SEED)
    episode = Episode(arena, SEED, "quadrotor")
    observation = episode.reset()
    expert = make("expert")
    expert.reset(episode.context())
    keys = ("time_s", "velocity_b", "acceleration_b", "goal_b", "position_w", "rotation_wb")
    rows: dict[str, list] = {k: [] for k in (*keys, "depth_m")}
    for _ in range(STEPS):
        for k in keys:
            rows[k].append(getattr(observation, k))
        rows["depth_m"].append(observation.depth_m[-1])
        observation = episode.advance(expert.plan(observation, arena))
    np.savez_compressed(path, **{k: np.asarray(v) for k, v in rows.items()})
    return path


def observations(path: Path) -> list[Observation]:
    """The recorded sequence as observations, each with its k-frame history (the first
    frame repeated at the start, as the episode pads it)."""
    from pilot.planners import make

    history = make("pilot").config["history"]
    with np.load(path) as d:
        data = {k: d[k] for k in d.files}
    out = []
    for i in range(len(data["time_s"])):
        frames = [data["depth_m"][max(j, 0)] for j in range(i - history + 1, i + 1)]
        out.append(Observation(float(data["time_s"][i]), np.stack(frames).astype(np.float32),
                               data["velocity_b"][i], data["acceleration_b"][i],
                               data["goal_b"][i], data["position_w"][i],
                               data["rotation_wb"][i]))
    return out


def student_plans(path: Path) -> list:
    from pilot.planners import make
    from pilot.sim.episode import Episode
    from pilot.world import make_arena

    student = make("pilot")
    student.reset(Episode(make_arena("quadrotor", ARENA, SEED), SEED, "quadrotor").context())
    return [student.plan(o).trajectory.control_points.tolist() for o in observations(path)]


def summary() -> dict[str, Any]:
    from pilot.eval.montecarlo import EvaluateConfig, evaluate

    with tempfile.TemporaryDirectory() as tmp:
        s = evaluate(EvaluateConfig(planner="pilot", arena=ARENA, trials=4, seed=SEED,
                                    out=str(Path(tmp) / "run"), progress=False)).summary
    return {k: s[k] for k in SUMMARY_KEYS}


def compute(directory: Path = GOLDEN_DIR) -> dict[str, Any]:
    """Everything ``golden.json`` holds, computed now (the observations read from
    ``directory``)."""
    return {"arenas": arena_hashes(), "expert_plan": expert_plan(),
            "student_plans": student_plans(directory / "observations.npz"),
            "summary": summary()}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python tests/golden/golden.py",
                                     description="re-record the regression guard's golden set")
    parser.add_argument("--update", action="store_true", help="rewrite golden.json")
    parser.add_argument("--observations", action="store_true",
                        help="also re-record observations.npz")
    parser.add_argument("--dir", type=Path, default=GOLDEN_DIR)
    args = parser.parse_args(argv)
    if not args.update:
        parser.error("pass --update to re-record (the tests compare)")
    args.dir.mkdir(parents=True, exist_ok=True)
    if args.observations or not (args.dir / "observations.npz").exists():
        record_observations(args.dir / "observations.npz")
    (args.dir / "golden.json").write_text(json.dumps(compute(args.dir), indent=1) + "\n")
    print(f"wrote {args.dir / 'golden.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
