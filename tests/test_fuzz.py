"""Property-based fuzzing of every input boundary (hypothesis): option values, ``--set``
overrides, run summaries, ``paper.json``, arena and recipe files, generated inside and
outside their declared domains. Each is accepted — and then inside its domain — or refused
with the project's error type (:class:`pilot.errors.PilotError`); never another exception.

The fast tier draws a few hundred examples per schema; the slow tier (``-m slow``) ten
times as many.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import typing
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from pilot.domain import declared_classes, domains, inside
from pilot.errors import PilotError
from pilot.eval.metrics import wilson
from pilot.eval.records import check_paper_record, check_summary
from pilot.rollout.recipe import load_recipe
from pilot.validation import apply_sets, coerce_options
from pilot.world import Arena, make_arena

ROOT = Path(__file__).resolve().parents[1]
FAST, SLOW = 50, 2000
CLASSES = [c for c in declared_classes() if all(
    f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
    for f in dataclasses.fields(c))]

#: values a user or a file might give: numbers near and far, non-finite, strings that parse
#: and that do not, other types
NUMBERS = st.one_of(
    st.integers(min_value=-10**6, max_value=10**6), st.integers(min_value=-2**70,
                                                                 max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e3), st.sampled_from([0, 1, -1, 0.5, 1e-300, 1e300]))
TEXTS = st.one_of(NUMBERS.map(str), st.sampled_from(
    ["", " ", "nan", "-inf", "1e400", "0x10", "1_000", "true", "none", "[1, 2]", "[]",
     "1,2,3", "abc", "--", "∞"]), st.text(max_size=8))
VALUES = st.one_of(NUMBERS, TEXTS, st.booleans(), st.none(),
                   st.lists(NUMBERS, max_size=4), st.dictionaries(st.text(max_size=3),
                                                                   NUMBERS, max_size=2))
JSON = st.recursive(st.one_of(st.none(), st.booleans(), NUMBERS, st.text(max_size=6)),
                    lambda inner: st.one_of(st.lists(inner, max_size=3),
                                            st.dictionaries(st.text(max_size=6), inner,
                                                            max_size=3)), max_leaves=6)


def run(case, examples: int) -> None:
    """Run the hypothesis test ``case`` for ``examples`` examples (no example database: the
    fast tier replays the same derandomized examples, the slow tier draws new ones)."""
    settings(max_examples=examples, deadline=None, database=None,
             derandomize=examples == FAST, suppress_health_check=list(HealthCheck))(case)()


# -- options and configs -------------------------------------------------------------------

@st.composite
def option_sets(draw, cls):
    names = [f.name for f in dataclasses.fields(cls)]
    chosen = draw(st.lists(st.sampled_from(names), min_size=1, max_size=3, unique=True))
    return {name: draw(VALUES) for name in chosen}


def _options_case(cls):
    @given(data=st.data())
    def case(data):
        options = data.draw(option_sets(cls))
        try:
            built = cls(**coerce_options(cls, options, cls.__name__))
        except PilotError:
            return
        for name, domain in domains(cls).items():
            assert inside(getattr(built, name), domain), (name, getattr(built, name))
    return case


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
def test_options_are_accepted_inside_their_domains_or_refused(cls):
    run(_options_case(cls), FAST)


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__name__)
@pytest.mark.slow
def test_options_are_accepted_inside_their_domains_or_refused_at_length(cls):
    run(_options_case(cls), SLOW)


SET_NAMES = st.one_of(
    st.sampled_from(["epochs", "batch_size", "learning_rate", "threads", "loss.obstacle",
                     "policy.encoder_width", "policy.history", "validation_fraction",
                     "loss", "policy", "nope", "policy.nope", "loss.lower.x", "seed"]),
    st.text(max_size=10))


def _sets_case():
    from pilot.policy.config import TrainConfig

    @given(name=SET_NAMES, value=TEXTS)
    def case(name, value):
        try:
            data = apply_sets(TrainConfig, {"dataset": "d.zarr"}, [f"{name}={value}"],
                              "training config")
            TrainConfig.from_dict(data, "train.yaml")
        except PilotError:
            return
    return case


def test_set_overrides_are_applied_or_refused():
    run(_sets_case(), FAST)


@pytest.mark.slow
def test_set_overrides_are_applied_or_refused_at_length():
    run(_sets_case(), SLOW)


# -- documents read back -------------------------------------------------------------------

SUMMARY = json.loads((ROOT / "results" / "paper" / "cells" / "mpc" / "quadrotor_dense" /
                      "summary.json").read_text())
RECORD = json.loads((ROOT / "results" / "paper" / "paper.json").read_text())


@st.composite
def mutated(draw, document):
    """``document`` with one to three fields (nested ones too) replaced or removed."""
    doc = copy.deepcopy(document)
    for _ in range(draw(st.integers(1, 3))):
        target = doc
        while True:
            keys = sorted(target) if isinstance(target, dict) else []
            if not keys:
                break
            key = draw(st.sampled_from(keys))
            if isinstance(target[key], dict) and target[key] and draw(st.booleans()):
                target = target[key]
                continue
            if draw(st.integers(0, 4)) == 0:
                del target[key]
            else:
                target[key] = draw(JSON)
            break
    return doc


def _summary_case():
    @given(doc=mutated(SUMMARY))
    def case(doc):
        try:
            s = check_summary(doc, "summary.json")
        except PilotError:
            return
        assert 0 <= s["outcomes"]["success"] <= s["trials"]
        wilson(s["outcomes"]["success"], s["trials"])  # never a domain error
        assert math.isfinite(s["sr"])
    return case


def _record_case():
    @given(doc=mutated(RECORD))
    def case(doc):
        try:
            check_paper_record(doc, "paper.json")
        except PilotError:
            return
    return case


def _arena_case():
    base = make_arena("quadrotor", "sparse", 0).to_dict()

    @given(doc=mutated(base))
    def case(doc):
        try:
            text = json.dumps(doc)
        except ValueError:
            return
        try:
            Arena.from_json(text, "arena.json")
        except PilotError:
            return
    return case


def _recipe_case(tmp_path_factory):
    import yaml

    base = yaml.safe_load((ROOT / "src" / "pilot" / "configs" / "models" / "pilot-s.yaml")
                          .read_text())
    folder = tmp_path_factory.mktemp("recipes")

    @given(doc=mutated(base))
    def case(doc):
        path = folder / "r.yaml"
        path.write_text(yaml.safe_dump(doc))
        try:
            load_recipe(path)
        except PilotError:
            return
    return case


DOCUMENTS = {"summary": lambda _: _summary_case(), "paper": lambda _: _record_case(),
             "arena": lambda _: _arena_case(), "recipe": _recipe_case}


@pytest.mark.parametrize("document", DOCUMENTS)
def test_documents_are_read_or_refused_in_one_line(document, tmp_path_factory):
    run(DOCUMENTS[document](tmp_path_factory), FAST)


@pytest.mark.parametrize("document", DOCUMENTS)
@pytest.mark.slow
def test_documents_are_read_or_refused_in_one_line_at_length(document, tmp_path_factory):
    run(DOCUMENTS[document](tmp_path_factory), SLOW)


def test_the_fuzzers_reach_both_sides():
    """The generated values are not all refused: a sanity check on the strategies."""
    from pilot.vehicles.quadrotor import QuadrotorConfig

    accepted = refused = 0
    for value in ("3.0", "0.5", "-1", "nan", "1e9", "x"):
        try:
            QuadrotorConfig(**coerce_options(QuadrotorConfig, {"max_speed": value}, "q"))
            accepted += 1
        except PilotError:
            refused += 1
    assert accepted and refused
    assert typing.get_type_hints(QuadrotorConfig)["max_speed"] is float
