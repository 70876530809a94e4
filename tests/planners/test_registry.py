"""pilot.planners: the registry, make / planner_class / available, and the option coercion
(pilot.validation.coerce_options) that turns ``KEY=VALUE`` strings into typed options."""

from __future__ import annotations

import dataclasses
import importlib
import json
from dataclasses import dataclass

import numpy as np
import pytest

import pilot.planners as planners
from pilot.deploy.runtime import Runtime
from pilot.errors import CheckpointError, ConfigError
from pilot.models import SHIPPED, SHIPPED_CHECKPOINT, SHIPPED_ONNX, shipped_files
from pilot.planners import REGISTRY, Planner, available, make, planner_class
from pilot.planners.straight import StraightPlanner
from pilot.planners.student import StudentPlanner, TorchStep
from pilot.sim import Episode
from pilot.validation import coerce_options
from pilot.world import make_arena

STUDENTS = ("pilot", "pilot-paper", "pilot-s", "pilot-a", "pilot-h5", "pilot-h15")
FIXEDWING_STUDENTS = ("pilot", "pilot-s")


def one_line_config_error(excinfo, *fragments: str) -> str:
    message = str(excinfo.value)
    assert isinstance(excinfo.value, ConfigError)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    return message


# --- the registry -----------------------------------------------------------------------
def test_available_lists_the_registry_in_order():
    assert available() == tuple(REGISTRY)
    assert set(available()) == {"straight", "expert", "ego", "navrl", *STUDENTS}


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_name_resolves_to_a_planner_with_a_dataclass_of_options(name):
    module, cls_name = REGISTRY[name].split(":")
    cls = planner_class(name)
    assert cls is getattr(importlib.import_module(module), cls_name)
    assert isinstance(cls, type) and issubclass(cls, Planner)
    assert cls.name == name  # what make() and the logs call it
    assert dataclasses.is_dataclass(cls.options_type)
    for f in dataclasses.fields(cls.options_type):  # every option has a default
        assert (f.default is not dataclasses.MISSING
                or f.default_factory is not dataclasses.MISSING), f.name
    if name in STUDENTS:
        assert issubclass(cls, StudentPlanner)
        assert cls.variant == ("pilot" if name == "pilot-paper" else name)


def test_an_unknown_planner_name_lists_the_known_ones():
    for call in (lambda: planner_class("egoo"), lambda: make("egoo")):
        with pytest.raises(ConfigError) as excinfo:
            call()
        one_line_config_error(excinfo, "'egoo'", "choose one of: " + ", ".join(REGISTRY))


def test_the_package_exports_what_it_documents():
    for name in planners.__all__:
        assert hasattr(planners, name), name


# --- make: options by field type ----------------------------------------------------------
def test_make_coerces_string_options_by_field_type():
    planner = make("straight", speed_fraction="0.5")
    assert isinstance(planner, StraightPlanner)
    assert planner.speed_fraction == 0.5 and isinstance(planner.speed_fraction, float)
    assert make("straight", speed_fraction=0.25).speed_fraction == 0.25
    assert make("straight").speed_fraction == 1.0
    # the expert's options: str | None, int | None, float | None fields
    expert = make("expert", obstacle_points="all", max_iter="200", guide_speed_m_s="none",
                  eps="1e-4")
    assert expert.options == {"obstacle_points": "all", "max_iter": 200,
                              "guide_speed_m_s": None, "eps": 1e-4}


@pytest.mark.parametrize("value", ["abc", "nan", "inf", "-inf", "", "1/2"])
def test_a_value_of_the_wrong_type_names_the_option_and_the_type(value):
    with pytest.raises(ConfigError) as excinfo:
        make("straight", speed_fraction=value)
    one_line_config_error(excinfo, "planner 'straight'", "'speed_fraction'", "finite number",
                          repr(value))


def test_an_unknown_option_names_it_and_lists_the_known_ones():
    with pytest.raises(ConfigError) as excinfo:
        make("straight", speed="0.5")
    one_line_config_error(excinfo, "'speed'", "speed_fraction")
    with pytest.raises(ConfigError) as excinfo:
        make("expert", obstacle_pts="all")
    one_line_config_error(excinfo, "'obstacle_pts'", "obstacle_points", "nearest_k")
    with pytest.raises(ConfigError) as excinfo:
        make("pilot", chekpoint="m.onnx")
    one_line_config_error(excinfo, "'chekpoint'", "checkpoint, threads, backend")


def test_the_domains_and_the_planners_own_checks_run_after_coercion():
    with pytest.raises(ConfigError) as excinfo:
        make("straight", speed_fraction="1.5")
    one_line_config_error(excinfo, "speed_fraction=1.5 is outside its domain", "0 < x ≤ 1")
    with pytest.raises(ConfigError, match=r"StraightOptions\.speed_fraction=1\.5 is outside"):
        StraightPlanner(1.5)
    with pytest.raises(ConfigError) as excinfo:
        make("pilot", threads="two")
    one_line_config_error(excinfo, "'threads'", "integer")
    with pytest.raises(ConfigError) as excinfo:
        make("pilot", threads="0")
    one_line_config_error(excinfo, "threads=0 is outside its domain", "1 ≤ x ≤ 1024")
    with pytest.raises(ConfigError) as excinfo:
        make("pilot", backend="tensorrt")
    one_line_config_error(excinfo, "'tensorrt'", "onnx, torch")


def test_every_student_ships_for_the_quadrotor_and_pilot_and_pilot_s_for_the_fixed_wing():
    assert {name for platform, name in SHIPPED if platform == "quadrotor"} == set(STUDENTS)
    assert {name for platform, name in SHIPPED if platform == "fixedwing"} == \
        set(FIXEDWING_STUDENTS)


@pytest.mark.parametrize("name", [s for s in STUDENTS if s not in FIXEDWING_STUDENTS])
def test_a_student_without_a_model_for_the_platform_needs_a_checkpoint(name):
    planner = make(name)
    with pytest.raises(CheckpointError) as excinfo:
        planner.reset(Episode(make_arena("fixedwing", "sparse", 0), 0).context())
    message = str(excinfo.value)
    assert name in message and "fixedwing" in message and "checkpoint=" in message
    assert "\n" not in message


@pytest.mark.parametrize(("platform", "name"), sorted(SHIPPED))
def test_each_shipped_student_flies_its_own_files_with_their_provenance(platform, name):
    files = shipped_files(name, platform)
    planner = make(name)
    planner.reset(Episode(make_arena(platform, "sparse", 0), 0).context())
    assert planner.checkpoint == str(files["onnx"])
    assert planner.config["platform"] == platform
    provenance = json.loads(files["json"].read_text())
    assert provenance["model"] == files["safetensors"].name
    assert provenance["onnx"] == files["onnx"].name
    assert provenance["variant"] == planner.variant
    assert {"commands", "dataset", "training"} <= set(provenance)
    assert files["safetensors"].stat().st_size < 4e6  # small: a few MB


def test_the_shipped_models_stay_under_20_mb_together():
    """The checkpoints; each ONNX export holds the same weights again (docs/student.md)."""
    sizes = [shipped_files(name, platform)["safetensors"].stat().st_size
             for platform, name in SHIPPED]
    assert sum(sizes) < 20e6


def test_pilot_without_options_flies_the_shipped_model_on_either_backend():
    onnx = make("pilot")
    assert onnx.backend == "onnx" and isinstance(onnx.network, Runtime)
    assert onnx.checkpoint == str(SHIPPED_ONNX) and SHIPPED_ONNX.is_file()
    torch_ = make("pilot", backend="torch", threads="1")
    assert torch_.backend == "torch" and isinstance(torch_.network, TorchStep)
    assert torch_.checkpoint == str(SHIPPED_CHECKPOINT) and SHIPPED_CHECKPOINT.is_file()
    assert onnx.config == torch_.config  # one model: the export records the same config
    assert onnx.config["variant"] == "pilot"
    # ... and the same network: one planning step from the same observation agrees
    episode = Episode(make_arena("quadrotor", "sparse", 4), 4)
    observation = episode.reset()
    plans = []
    for planner in (onnx, torch_):
        planner.reset(episode.context())
        plans.append(planner.plan(observation))
    times = np.linspace(0.0, plans[0].trajectory.horizon, 31)
    a, b = (p.trajectory.position(times) for p in plans)
    np.testing.assert_allclose(a, b, atol=1e-4)
    # a world-frame plan that starts at the vehicle (the trained model's first control
    # point is its own output, relative to the vehicle: near zero, not pinned)
    np.testing.assert_allclose(a[0], observation.position_w, atol=1e-2)
    assert np.all(np.isfinite(a))


# --- coerce_options itself ----------------------------------------------------------------
@dataclass(frozen=True)
class Everything:
    flag: bool = False
    count: int = 1
    rate: float = 1.0
    label: str = "x"
    name: str | None = None
    cap: int | None = None
    vector: tuple[float, float, float] = (0.0, 0.0, 0.0)
    sizes: tuple[int, ...] = ()


def coerce(**options):
    return coerce_options(Everything, options, "thing")


@pytest.mark.parametrize("word, value", [("true", True), ("True", True), ("YES", True),
                                         ("1", True), ("false", False), ("No", False),
                                         ("0", False)])
def test_bool_words(word, value):
    assert coerce(flag=word) == {"flag": value}


def test_typed_values_pass_through_and_strings_are_parsed():
    assert coerce(flag=True, count=3, rate=2, label="y") == {
        "flag": True, "count": 3, "rate": 2.0, "label": "y"}
    assert isinstance(coerce(rate=2)["rate"], float)
    assert coerce(count="3", rate="1e-3") == {"count": 3, "rate": 1e-3}
    assert coerce(count=np.int64(4), rate=np.float32(0.5)) == {"count": 4, "rate": 0.5}
    assert coerce() == {}


@pytest.mark.parametrize("word", ["none", "None", "null"])
def test_none_words_only_where_none_is_allowed(word):
    assert coerce(name=word, cap=word) == {"name": None, "cap": None}
    assert coerce(label=word) == {"label": word}  # a plain str field keeps the word
    with pytest.raises(ConfigError) as excinfo:
        coerce(rate=word)
    one_line_config_error(excinfo, "'rate'", "finite number")


def test_optional_fields_take_their_type_or_none():
    assert coerce(name="abc", cap="7") == {"name": "abc", "cap": 7}
    assert coerce(name=None, cap=None) == {"name": None, "cap": None}
    with pytest.raises(ConfigError) as excinfo:
        coerce(cap="seven")
    one_line_config_error(excinfo, "'cap'", "an integer or none", "'seven'")


@pytest.mark.parametrize("text", ["[1,2,3]", "1,2,3", "[1.0, 2, 3e0]", " 1, 2 ,3 "])
def test_tuples_from_json_lists_or_commas(text):
    assert coerce(vector=text) == {"vector": (1.0, 2.0, 3.0)}


def test_tuples_from_sequences_and_variable_length_tuples():
    assert coerce(vector=[1, 2, 3]) == {"vector": (1.0, 2.0, 3.0)}
    assert coerce(vector=(1, 2, 3)) == {"vector": (1.0, 2.0, 3.0)}
    assert coerce(sizes="4,5,6,7") == {"sizes": (4, 5, 6, 7)}
    assert coerce(sizes="[]") == {"sizes": ()}


@pytest.mark.parametrize("text", ["1,2", "[1,2,3,4]", "1,nan,3", "[1,2", "1,x,3", 5])
def test_a_wrong_tuple_is_refused_naming_its_length(text):
    with pytest.raises(ConfigError) as excinfo:
        coerce(vector=text)
    one_line_config_error(excinfo, "thing option 'vector'", "a list of 3 numbers",
                          repr(text))


@pytest.mark.parametrize("field, value, wants", [
    ("flag", "maybe", "a boolean"), ("flag", "2", "a boolean"),
    ("count", "3.5", "an integer"), ("count", "many", "an integer"),
    ("count", True, "an integer"), ("count", 3.0, "an integer"),
    ("rate", "abc", "a finite number"), ("rate", "nan", "a finite number"),
    ("rate", "inf", "a finite number"), ("rate", float("nan"), "a finite number"),
    ("rate", True, "a finite number"), ("label", 3, "a string"),
])
def test_a_wrong_value_names_the_option_the_type_and_the_value(field, value, wants):
    with pytest.raises(ConfigError) as excinfo:
        coerce(**{field: value})
    one_line_config_error(excinfo, f"thing option {field!r}", wants, repr(value))


def test_an_unknown_key_is_named_with_the_known_ones():
    with pytest.raises(ConfigError) as excinfo:
        coerce(rate="1", colour="red")
    one_line_config_error(excinfo, "thing has no option 'colour'",
                          "flag, count, rate, label, name, cap, vector, sizes")
