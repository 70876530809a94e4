"""``pilot make``'s last stage: the shipped files of a recipe, and their provenance.

Run in the make's root (:mod:`.make`): ``<stem>.safetensors`` is a byte copy of the chosen
checkpoint (the training run's ``model.safetensors``, DAgger round ``ship_round``'s, or
``train_rl``'s ``best.safetensors``); ``<stem>.onnx`` its export (the student's
:func:`pilot.deploy.export.export_onnx`, the NavRL network's own), rewritten to read its
weights from the checkpoint beside it (:func:`pilot.deploy.share.share_weights`);
``<stem>.json`` the provenance (:func:`write_provenance`). ``src/pilot/models/`` holds the
shipped ones; copying the three files there ships a made model.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform as platform_module
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from pilot.rollout.recipe import Recipe


def machine() -> str:
    """The CPU's model name and the cores this process may use."""
    name = platform_module.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                name = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return f"{cores}-core {name}"


def sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def copy_atomic(source: Path, target: Path) -> None:
    tmp = target.with_name(target.name + ".partial")
    shutil.copyfile(source, tmp)
    tmp.replace(target)


def chosen_checkpoint(recipe: Recipe) -> Path:
    """The checkpoint the recipe ships (relative to the make's root)."""
    if recipe.train_rl is not None:
        return Path(recipe.train_rl.out) / "best.safetensors"
    if recipe.ship_round is not None:
        return Path(recipe.dagger.out) / f"round-{recipe.ship_round}" / "model.safetensors"
    return Path(recipe.train.out) / "model.safetensors"


def ship(recipe: Recipe) -> dict[str, int]:
    """Copy, export and share (module docstring); the sharing's byte counts."""
    from pilot.deploy.share import share_weights

    model, onnx = Path(f"{recipe.stem}.safetensors"), Path(f"{recipe.stem}.onnx")
    copy_atomic(chosen_checkpoint(recipe), model)
    partial = Path(f"{recipe.stem}.partial.onnx")
    if recipe.train_rl is not None:
        from pilot.baselines.navrl.network import export_onnx, load_network

        export_onnx(load_network(model), partial)
    else:
        from pilot.deploy.export import export_onnx

        export_onnx(model, partial)
    partial.replace(onnx)
    return share_weights(onnx)


def _store_facts(path: str) -> dict[str, Any]:
    from pilot.data.schema import OUTCOMES
    from pilot.data.store import DemoStore

    store = DemoStore(path)
    outcomes = store.read("episode_outcome")
    seeds = store.read("episode_seed")
    return {"path": path, "episodes": int(store.committed.episodes),
            "steps": int(store.committed.steps),
            "seeds": f"{int(seeds.min())}-{int(seeds.max())}" if len(seeds) else "",
            "success_share": round(float(np.mean(outcomes == OUTCOMES.index("success"))), 3)}


def _history(run: Path) -> list[dict[str, Any]]:
    path = run / "history.jsonl"
    return [json.loads(line) for line in path.read_text().splitlines() if line.strip()] \
        if path.exists() else []


def write_provenance(recipe: Recipe, state: dict[str, Any]) -> Path:
    """``<stem>.json``: what the files are, the command and recipe that made them, each
    stage's wall time (s), the data, the training's last validation row, the DAgger rounds
    and the machine."""
    model, onnx = Path(f"{recipe.stem}.safetensors"), Path(f"{recipe.stem}.onnx")
    provenance: dict[str, Any] = {
        "model": model.name, "onnx": onnx.name,
        "sha256": sha256(model) if model.exists() else None,
        "planner": recipe.planner, "platform": recipe.platform, "protocol": recipe.protocol,
        "commands": [f"pilot make {recipe.name}"],
        "stages": [{"stage": name, "wall_s": row["wall_s"], "done": row["done"]}
                   for name, row in state["stages"].items()],
        "total_wall_s": round(sum(r["wall_s"] for r in state["stages"].values()), 1),
        "dataset": [_store_facts(c.out) for c in recipe.collect if Path(c.out).exists()],
    }
    if recipe.train is not None:
        last = (_history(Path(recipe.train.out)) or [{}])[-1]
        provenance["training"] = {
            "epochs": recipe.train.epochs, "seed": recipe.train.seed,
            "final_validation": {k: v for k, v in last.items() if k.startswith("val_")}}
    if recipe.dagger is not None:
        rounds = Path(recipe.dagger.out) / "rounds.jsonl"
        provenance["dagger"] = {
            "shipped_round": recipe.ship_round,
            "rounds": [json.loads(line) for line in rounds.read_text().splitlines()
                       if line.strip()] if rounds.exists() else []}
    provenance["recipe"] = recipe.to_dict()
    provenance["machine"] = machine()
    path = Path(f"{recipe.stem}.json")
    path.write_text(json.dumps(provenance, indent=1) + "\n")
    return path
