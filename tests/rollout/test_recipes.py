"""The shipped models' recipes: each loads, and reproduces its shipped checkpoint's config."""

from __future__ import annotations

import json
import shlex

import pytest

from pilot.cli import build_parser, main
from pilot.errors import ConfigError
from pilot.models import SHIPPED, SHIPPED_BASELINES, shipped_files
from pilot.rollout.recipe import RECIPES, dagger_config, load_recipe, recipe_names, train_config

NAMES = recipe_names()


def test_every_shipped_model_has_one_recipe():
    stems = {load_recipe(name).stem: name for name in NAMES}
    assert set(stems) == set(SHIPPED.values()) | set(SHIPPED_BASELINES.values())
    assert len(stems) == len(NAMES)
    for (platform, planner), stem in {**SHIPPED, **SHIPPED_BASELINES}.items():
        recipe = load_recipe(stems[stem])
        assert (recipe.platform, recipe.planner) == (platform, planner)
        provenance = json.loads(shipped_files(planner, platform)["json"].read_text())
        assert provenance["commands"] == [f"pilot make {recipe.name}"]
        assert provenance["recipe"] == f"src/pilot/configs/models/{recipe.name}.yaml"


def _provenance(recipe):
    return json.loads(shipped_files(recipe.planner, recipe.platform)["json"].read_text())


@pytest.mark.parametrize("name", [n for n in NAMES if n != "navrl"])
def test_a_recipe_resolves_to_its_shipped_checkpoints_config(name):
    """The policy config in the shipped checkpoint's header is the recipe's, and its
    training record (epochs, seed, the stores trained on) is the shipped stage's."""
    from pilot.policy.checkpoint import read_metadata, read_policy_config

    recipe = load_recipe(name)
    checkpoint = shipped_files(recipe.planner, recipe.platform)["safetensors"]
    assert recipe.train.policy_config(recipe.platform) == read_policy_config(checkpoint)
    training = json.loads(read_metadata(checkpoint)["training"])
    assert training["seed"] == recipe.train.seed
    if recipe.ship_round is None:
        assert (training["epochs"], training["dataset"]) == (recipe.train.epochs,
                                                           recipe.train.dataset)
    else:
        d = recipe.dagger
        assert training["epochs"] == d.epochs
        assert training["dataset"] == [*d.data, f"{d.out}/dagger.zarr"]
        assert _provenance(recipe)["dagger"]["shipped_round"] == recipe.ship_round
        assert d.train == recipe.train and d.init == f"{recipe.train.out}/model.safetensors"


@pytest.mark.parametrize("name", NAMES)
def test_a_recipes_collections_are_the_commands_that_made_the_shipped_data(name):
    recipe = load_recipe(name)
    made_with = [c for c in _provenance(recipe)["made_with"] if c.startswith("pilot collect")]
    assert len(made_with) == len(recipe.collect)
    for command, stage in zip(made_with, recipe.collect, strict=True):
        args = build_parser().parse_args(shlex.split(command)[1:])
        assert (stage.platform, stage.arena, stage.episodes, stage.seed, stage.perturb_mps,
                stage.out) == (args.platform, args.arena, args.episodes, args.seed,
                               args.perturb, args.out)


def test_the_navrl_recipe_is_the_shipped_runs_settings():
    from dataclasses import asdict

    recipe = load_recipe("navrl")
    training = _provenance(recipe)["training"]
    assert asdict(recipe.train_rl) == {k: v for k, v in training.items()
                                       if k not in ("wall_s", "steps_per_s")}


def test_pilot_train_and_dagger_take_a_recipe_name():
    recipe = load_recipe("pilot")
    assert train_config("pilot") == recipe.train
    shorter = train_config("pilot", sets=["seed=5"], epochs=1)
    assert (shorter.epochs, shorter.seed, shorter.dataset) == (1, 5, recipe.train.dataset)
    assert dagger_config("pilot", rounds=2).rounds == 2
    with pytest.raises(ConfigError, match="has no dagger stage"):
        dagger_config("pilot-s")
    with pytest.raises(ConfigError, match="no recipe 'pilot-x'"):
        load_recipe("pilot-x")


def test_a_ship_round_outside_its_domain_or_the_dagger_stage_is_refused():
    with pytest.raises(ConfigError, match=r"--set ship_round=0 is outside its domain 1 ≤ x"):
        load_recipe("pilot", sets=["ship_round=0"])
    with pytest.raises(ConfigError, match="ship_round must be a round of the dagger stage"):
        load_recipe("pilot", sets=["ship_round=4", "dagger.rounds=3"])
    with pytest.raises(ConfigError, match=r"DaggerConfig\.rounds=0 is outside its domain"):
        dagger_config("pilot", rounds=0)


def test_the_cli_resolves_a_packaged_recipe_for_train(capsys):
    assert main(["train", "--config", "pilot", "--set", "policy.encoder_widht=8"]) == 2
    assert "has no field 'policy.encoder_widht'" in capsys.readouterr().err
    assert main(["make", "--list"]) == 0
    assert capsys.readouterr().out.split() == NAMES


def test_recipes_are_package_data():
    """pyproject ships the recipe folder with the package (a wheel has them)."""
    from pathlib import Path

    import tomllib

    pyproject = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())
    data = pyproject["tool"]["setuptools"]["package-data"]
    assert "configs/models/*.yaml" in data["pilot"]
    assert RECIPES.name == "models" and len(NAMES) == 9
