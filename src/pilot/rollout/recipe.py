"""Recipes: every stage that makes a shipped model, in one YAML file (``pilot make``).

The shipped models' recipes are package data, ``pilot/configs/models/<name>.yaml``
(:func:`recipe_path`; ``pilot make --list`` names them). A recipe is a mapping:

=============  ===========================================================================
``name``       the recipe's name (its file's stem)
``platform``   the vehicle (``quadrotor``, ``fixedwing``)
``planner``    the planner name it ships as (``pilot.models.SHIPPED``'s key)
``stem``       the shipped files' stem: ``<stem>.safetensors``, ``.onnx``, ``.json``
``protocol``   one line on how it is made, for its provenance
``collect``    a list of :class:`~pilot.rollout.collect.CollectConfig` (``pilot collect``)
``train``      a :class:`~pilot.policy.config.TrainConfig` (``pilot train``), or null
``train_rl``   a :class:`~pilot.rollout.train_rl.RLConfig` (``pilot train-rl``), or null
``dagger``     a :class:`~pilot.rollout.dagger.DaggerConfig` (``pilot dagger``), or null;
               ``train``, ``init`` and ``data`` may be left out: the recipe's training
               stage, its ``model.safetensors`` and its datasets
``ship_round`` null: the training run ships (``train_rl``'s ``best.safetensors`` for an RL
               recipe); r: DAgger round r's student
=============  ===========================================================================

Every path in a recipe is relative to the make's root (``pilot make`` runs the stages with
the root as working directory), so a made model's files record the same relative paths as
the shipped ones. ``--set STAGE.FIELD=VALUE`` sets any field (``train.epochs=1``,
``collect.0.episodes=2``, ``dagger.rounds=1``; :func:`pilot.validation.apply_sets`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.policy.config import TrainConfig
from pilot.rollout.collect import CollectConfig
from pilot.rollout.dagger import MAX_ROUNDS, DaggerConfig
from pilot.rollout.train_rl import RLConfig
from pilot.sim.episode import EpisodeConfig
from pilot.validation import apply_sets, check_choice, coerce_options, read_config
from pilot.world import PLATFORMS

#: the shipped models' recipes (package data)
RECIPES = Path(__file__).resolve().parents[1] / "configs" / "models"


def recipe_names() -> list[str]:
    """The packaged recipes, by name."""
    return sorted(p.stem for p in RECIPES.glob("*.yaml"))


def recipe_path(name_or_path: str | Path) -> Path:
    """A recipe file: a packaged recipe's name (``pilot-s``) or a path to a YAML file."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml", ".json") or path.exists():
        return path
    if (RECIPES / f"{name_or_path}.yaml").is_file():
        return RECIPES / f"{name_or_path}.yaml"
    raise ConfigError(f"no recipe {str(name_or_path)!r}: give a recipe file or one of "
                      f"{', '.join(recipe_names())}")


def _build(kind: type, value: Any, what: str) -> Any:
    """A stage's config from its mapping (its ``episode`` mapping too), or as given."""
    if value is None or isinstance(value, kind):
        return value
    if not isinstance(value, dict):
        raise ConfigError(f"{what} must be a mapping of fields, got {value!r}")
    value = dict(value)
    if isinstance(value.get("episode"), dict):
        value["episode"] = EpisodeConfig(**coerce_options(EpisodeConfig, value["episode"],
                                                          f"{what}.episode"))
    if kind is TrainConfig:
        return TrainConfig.from_dict(value, what)
    try:
        return kind(**coerce_options(kind, value, what))
    except TypeError as err:  # a required field missing
        raise ConfigError(f"{what}: {err}") from None


@dataclass(frozen=True)
class Recipe:
    """One shipped model's stages (module docstring); checked on creation."""

    name: str
    platform: str
    planner: str
    stem: str
    protocol: str = ""
    collect: list[CollectConfig] = field(default_factory=list)
    train: TrainConfig | None = None
    train_rl: RLConfig | None = None
    dagger: DaggerConfig | None = None
    ship_round: int | None = bounded(None, ge=1, le=MAX_ROUNDS, kind="computational",
                                     note="a round of the dagger stage, 1 … its rounds: "
                                          "DaggerConfig.rounds' bound")

    def __post_init__(self) -> None:
        check_choice(self.platform, PLATFORMS, "platform")
        check_domains(self)
        for name in ("name", "planner", "stem"):
            if not (isinstance(getattr(self, name), str) and getattr(self, name)):
                raise ConfigError(f"recipe {name} must be a non-empty string")
        if Path(self.stem).name != self.stem or self.stem in (".", ".."):
            raise ConfigError(f"recipe stem {self.stem!r} must be a plain file name (the "
                              f"shipped files are written into the make's root)")
        from pilot.planners import available

        check_choice(self.planner, available(), "planner")
        if not isinstance(self.collect, list):
            raise ConfigError(f"collect must be a list of collections, got {self.collect!r}")
        set_ = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        set_("collect", [_build(CollectConfig, c, f"collect.{i}")
                         for i, c in enumerate(self.collect)])
        set_("train", _build(TrainConfig, self.train, "train"))
        set_("train_rl", _build(RLConfig, self.train_rl, "train_rl"))
        if (self.train is None) == (self.train_rl is None):
            raise ConfigError("a recipe has one training stage: train or train_rl")
        for i, c in enumerate(self.collect):
            if not isinstance(c, CollectConfig):
                raise ConfigError(f"collect.{i} must be a mapping of collection settings, got "
                                  f"{c!r:.40}")
            if c.platform != self.platform:
                raise ConfigError(f"collect.{i} flies the {c.platform}; the recipe makes a "
                                  f"{self.platform} model")
        if self.dagger is not None:
            if self.train is None:
                raise ConfigError("dagger needs the train stage (its round 0)")
            given = dict(self.dagger) if isinstance(self.dagger, dict) else {
                f.name: getattr(self.dagger, f.name) for f in fields(self.dagger)}
            datasets = [self.train.dataset] if isinstance(self.train.dataset, str) \
                else list(self.train.dataset)
            defaults = {"train": self.train, "data": datasets,
                        "init": str(Path(self.train.out) / "model.safetensors")}
            set_("dagger", _build(DaggerConfig, {**defaults, **given}, "dagger"))
        if self.ship_round is not None and not (
                self.dagger is not None and isinstance(self.ship_round, int)
                and 1 <= self.ship_round <= self.dagger.rounds):
            raise ConfigError(f"ship_round must be a round of the dagger stage (1 … its "
                              f"rounds), got {self.ship_round!r}")

    def with_progress(self, progress: bool) -> Recipe:
        """The recipe with every stage's progress bars on or off."""
        dagger = self.dagger and replace(self.dagger, progress=progress)
        return replace(self, collect=[replace(c, progress=progress) for c in self.collect],
                       dagger=dagger)

    def to_dict(self) -> dict[str, Any]:
        """Plain JSON data (what the provenance records)."""
        from pilot.validation import fingerprint

        return fingerprint(self, ())


def _read(name_or_path: str | Path) -> tuple[Path, dict[str, Any]]:
    path = recipe_path(name_or_path)
    return path, read_config(path, "recipe", {f.name for f in fields(Recipe)}, {})


def load_recipe(name_or_path: str | Path, sets: Sequence[str] = ()) -> Recipe:
    """A recipe by name or file, ``sets`` (``STAGE.FIELD=VALUE``) applied; one ConfigError
    naming the file for anything wrong."""
    path, data = _read(name_or_path)
    data = apply_sets(Recipe, data, sets, "recipe")
    try:
        return Recipe(**data)
    except (TypeError, ConfigError) as err:  # an unknown field; a bad value
        raise ConfigError(f"{path}: {err}") from None


def _is_recipe(config: str | Path) -> bool:
    """``config`` names a packaged recipe (not an existing file)."""
    return not Path(config).exists() and (RECIPES / f"{config}.yaml").is_file()


def train_config(config: str | Path, sets: Sequence[str] = (), **overrides) -> TrainConfig:
    """``pilot train --config``: a training config file (paths relative to the working
    directory) or a packaged recipe's name (its ``train`` stage; ``pilot train --config
    pilot``), ``overrides`` (not None) and ``sets`` applied."""
    if not _is_recipe(config):
        return TrainConfig.load(config, sets=sets, **overrides)
    path, data = _read(config)
    train = {**(data.get("train") or {}), **{k: v for k, v in overrides.items() if v is not None}}
    train = apply_sets(TrainConfig, train, sets, "training config")
    return TrainConfig.from_dict(train, f"{path} (train)")


def dagger_config(config: str | Path, sets: Sequence[str] = (), **overrides) -> DaggerConfig:
    """``pilot dagger --config``: a DAgger config file or a packaged recipe's name (its
    ``dagger`` stage, completed from its ``train`` stage)."""
    if not _is_recipe(config):
        return DaggerConfig.load(config, sets=sets, **overrides)
    recipe = load_recipe(config)
    if recipe.dagger is None:
        raise ConfigError(f"recipe {config!r} has no dagger stage")
    given = {f.name: getattr(recipe.dagger, f.name) for f in fields(DaggerConfig)}
    given.update({k: v for k, v in overrides.items() if v is not None})
    return DaggerConfig.from_dict(apply_sets(DaggerConfig, given, sets, "DAgger config"),
                                  f"{recipe_path(config)} (dagger)")
