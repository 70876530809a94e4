"""``pilot make NAME``: a shipped model from nothing, by its recipe (:mod:`.recipe`).

The stages run in order, in the make's root (default ``make/<name>``, the working
directory while they run, so every relative path of the recipe lands under it):

1. ``collect-<i>``: each collection (``pilot collect``) into its store, e.g.
   ``data/quadrotor-dart.zarr``;
2. ``train`` (``pilot train``) or ``train_rl`` (``pilot train-rl``), e.g. ``runs/…/``;
3. ``dagger`` (``pilot dagger``), if the recipe has one;
4. ``ship``: the chosen checkpoint (the training run's, or DAgger round ``ship_round``'s)
   copied to ``<stem>.safetensors``, exported to ``<stem>.onnx`` (``pilot export``) and
   rewritten to read its weights from the checkpoint (``python -m pilot.deploy.share``),
   then ``<stem>.json``, the provenance: the recipe, each stage's wall time, the data, the
   training and the machine.

``<root>/make.json`` records each stage's settings, wall time (s, summed over the processes
that worked on it) and whether it finished. Running the same make again skips the finished
stages (a finished make is a no-op); a stage that was interrupted continues through its
own resume path (a collection after its last committed episode, a training run from its
last finished epoch, DAgger from its last committed episode or epoch), which needs
``--resume``. A finished stage whose settings the recipe (or ``--set``) now changes is
refused, as is a root that holds anything but a make of the same recipe.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pilot.errors import ConfigError
from pilot.rollout import ship as shipping
from pilot.rollout.recipe import Recipe
from pilot.validation import fingerprint

STATE = "make.json"
#: settings that change no stage's output (a rerun may change them)
RUN_ONLY = ("workers", "executor", "ray_address", "progress", "threads", "device")


@dataclass
class MakeResult:
    root: Path
    files: dict[str, Path]  # safetensors, onnx, json
    stages: dict[str, dict[str, Any]]  # make.json's: wall_s, done, ran (this process)


@contextmanager
def working_directory(path: Path) -> Iterator[None]:
    previous = Path.cwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(previous)


def stages(recipe: Recipe) -> list[tuple[str, Any]]:
    """(name, config) of every stage, in order; ``ship``'s config is the recipe's stem,
    planner and shipped round."""
    out: list[tuple[str, Any]] = [(f"collect-{i}", c) for i, c in enumerate(recipe.collect)]
    out.append(("train", recipe.train) if recipe.train else ("train_rl", recipe.train_rl))
    if recipe.dagger is not None:
        out.append(("dagger", recipe.dagger))
    out.append(("ship", {"stem": recipe.stem, "planner": recipe.planner,
                         "ship_round": recipe.ship_round}))
    return out


def _settings(config: Any) -> dict[str, Any]:
    """A stage's settings as JSON data, less what changes no output (:data:`RUN_ONLY`)."""
    data = fingerprint(config, ()) if not isinstance(config, dict) else dict(config)

    def strip(d: Any) -> Any:
        if isinstance(d, dict):
            return {k: strip(v) for k, v in d.items() if k not in RUN_ONLY}
        return d
    return strip(data)


def _state(root: Path, recipe: Recipe, resume: bool) -> dict[str, Any]:
    """make.json, checked against this recipe (or a new one for an empty root)."""
    path = root / STATE
    if not path.exists():
        if root.exists() and any(root.iterdir()):
            raise ConfigError(f"{root} exists and holds no make; use another --out")
        root.mkdir(parents=True, exist_ok=True)
        return {"recipe": recipe.name, "stages": {}}
    state = json.loads(path.read_text())
    if state.get("recipe") != recipe.name:
        raise ConfigError(f"{root} holds a make of {state.get('recipe')!r}, not "
                          f"{recipe.name!r}; use another --out")
    for name, config in stages(recipe):
        row = state["stages"].get(name)
        if row and row.get("done") and row["settings"] != _settings(config):
            changed = sorted(k for k in set(row["settings"]) | set(_settings(config))
                             if row["settings"].get(k) != _settings(config).get(k))
            raise ConfigError(f"{root}: stage {name} finished with other settings "
                              f"({', '.join(changed)}); use another --out")
    begun = any(r.get("wall_s") for r in state["stages"].values())
    finished = all(state["stages"].get(n, {}).get("done") for n, _ in stages(recipe))
    if begun and not finished and not resume:
        raise ConfigError(f"{root} holds an unfinished make of {recipe.name}; pass --resume "
                          f"to continue it")
    return state


def _write_state(root: Path, state: dict[str, Any]) -> None:
    tmp = root / f"{STATE}.partial"
    tmp.write_text(json.dumps(state, indent=1) + "\n")
    tmp.replace(root / STATE)


def _run_stage(name: str, config: Any, recipe: Recipe, progress: bool) -> None:
    """One stage, resuming what an earlier process left (module docstring)."""
    if name.startswith("collect-"):
        from pilot.rollout.collect import collect

        collect(config)
    elif name == "train":
        from pilot.policy.train import train

        train(config, resume=True, progress=progress)
    elif name == "train_rl":
        from pilot.rollout.train_rl import train_rl

        train_rl(config, resume=(Path(config.out) / "last.zip").exists(), progress=progress)
    elif name == "dagger":
        from pilot.rollout.dagger import dagger

        dagger(config)
    else:
        shipping.ship(recipe)


def make(recipe: Recipe, root: str | Path, resume: bool = False, progress: bool = True,
         say=print) -> MakeResult:
    """Run (or continue) ``recipe``'s stages in ``root``; ``say`` gets one line as each
    stage starts and ends."""
    recipe = recipe.with_progress(progress)
    root = Path(root).resolve()
    state = _state(root, recipe, resume)
    plan = stages(recipe)
    for i, (name, config) in enumerate(plan, start=1):
        row = state["stages"].setdefault(name, {"wall_s": 0.0, "done": False})
        row["ran"] = False
        if row["done"]:
            say(f"pilot make {recipe.name}: [{i}/{len(plan)}] {name}: done before "
                f"({row['wall_s']:.0f} s)")
            continue
        say(f"pilot make {recipe.name}: [{i}/{len(plan)}] {name} …")
        row["settings"], row["ran"] = _settings(config), True
        started = time.perf_counter()
        try:
            with working_directory(root):
                _run_stage(name, config, recipe, progress)
            row["done"] = True
        finally:
            row["wall_s"] = round(row["wall_s"] + time.perf_counter() - started, 1)
            _write_state(root, state)
        say(f"pilot make {recipe.name}: [{i}/{len(plan)}] {name} done in "
            f"{row['wall_s']:.0f} s")
    if any(row["ran"] for row in state["stages"].values()):
        with working_directory(root):
            shipping.write_provenance(recipe, state)
    files = {s: root / f"{recipe.stem}.{s}" for s in ("safetensors", "onnx", "json")}
    return MakeResult(root, files, state["stages"])


__all__ = ["MakeResult", "make", "stages"]
