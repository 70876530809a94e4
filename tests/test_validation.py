"""apply_sets: the dotted NAME=VALUE overrides of pilot train / dagger / make."""

from __future__ import annotations

import re

import pytest

from pilot.cli import main
from pilot.errors import ConfigError
from pilot.policy.config import TrainConfig
from pilot.validation import apply_sets, parse_sets


def test_values_are_coerced_by_field_type():
    data = apply_sets(TrainConfig, {"policy": {"variant": "pilot"}},
                      ["policy.encoder_width=32", "seed=2", "learning_rate=5e-4", "bf16=true",
                       "init=none", "dataset=[a.zarr, b.zarr]", "success_only=[true, false]",
                       "loss.obstacle=0.5"], "training config")
    assert data["policy"] == {"variant": "pilot", "encoder_width": 32}
    assert (data["seed"], data["learning_rate"], data["bf16"], data["init"]) == (2, 5e-4, True,
                                                                                 None)
    assert data["dataset"] == ["a.zarr", "b.zarr"] and data["success_only"] == [True, False]
    config = TrainConfig.from_dict(data)
    assert config.policy.encoder_width == 32 and config.loss.obstacle == 0.5


@pytest.mark.parametrize(("pair", "message"), [
    ("policy.encoder_widht=3", "has no field 'policy.encoder_widht'; it takes: variant"),
    ("sed=3", "has no field 'sed'"),
    ("seed=three", "--set seed wants an integer, got 'three'"),
    ("bf16=maybe", "--set bf16 wants a boolean"),
    ("learning_rate=nan", "--set learning_rate wants a finite number"),
    ("seed.x=1", "seed has no fields"),
    ("seed", "expects NAME=VALUE"),
])
def test_a_bad_name_or_value_is_one_config_error(pair, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")):
        apply_sets(TrainConfig, {}, [pair], "training config")


def test_a_name_given_twice_is_refused():
    with pytest.raises(ConfigError, match="given twice"):
        parse_sets(["seed=1", "seed=2"])


def test_a_value_outside_its_fields_domain_is_refused_where_it_is_set():
    for pair, message in (("epochs=0", "--set epochs=0 is outside its domain 1 ≤ x ≤ 100000"),
                          ("policy.encoder_output_stride=8",
                           "--set policy.encoder_output_stride=8 is outside its domain 16 ≤ x"),
                          ("loss.lower=-1", "--set loss.lower=-1 is outside its domain 0 ≤ x"),
                          ("threads=-1", "--set threads=-1 is outside its domain 0 ≤ x ≤ 1024")):
        with pytest.raises(ConfigError, match=re.escape(message)):
            apply_sets(TrainConfig, {}, [pair], "training config")
    with pytest.raises(ConfigError, match=re.escape("TrainConfig.epochs=0 is outside its")):
        TrainConfig.from_dict({"epochs": 0})


def test_the_other_checks_are_the_configs_own():
    for pair, message in (("policy.encoder_output_stride=24", "must be 16 or 32"),
                          ("batch_size=60", "must be a multiple of window"),
                          ("epochs=2.5", "--set epochs wants an integer")):
        with pytest.raises(ConfigError, match=message):
            TrainConfig.from_dict(apply_sets(TrainConfig, {}, [pair], "training config"))


def test_the_cli_reports_a_bad_set_in_one_line(tmp_path, capsys):
    config = tmp_path / "t.yaml"
    config.write_text("policy: {variant: pilot}\n")
    assert main(["train", "--config", str(config), "--set", "policy.widht=3"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pilot: error: ") and len(err.strip().splitlines()) == 1
    assert main(["train", "--config", str(config), "--set", "epochs=-1"]) == 2
    assert "--set epochs=-1 is outside its domain" in capsys.readouterr().err


def test_a_list_of_numbers_refuses_strings_and_booleans():
    from pilot.validation import field_vector

    for value in (["-2", "22"], [True, 1.0], [1.0, b"2"]):
        with pytest.raises(ConfigError, match="must be a list of 2 numbers"):
            field_vector(value, "bounds.x", 2)
    assert field_vector([1, 2.5], "bounds.x", 2).tolist() == [1.0, 2.5]
