"""The declared domains (pilot.domain): every number a user can set declares one, and for
every declared field a value just outside each bound is refused with one ConfigError naming
the field and one just inside is accepted."""

from __future__ import annotations

import argparse
import dataclasses
import math
import typing

import pytest

from pilot.domain import Domain, Flag, bounded, check_domains, declared_classes, domains
from pilot.errors import ConfigError
from pilot.rollout.recipe import load_recipe

CLASSES = declared_classes()

#: numbers a user sets that have one valid value, checked as such (no interval)
ONE_VALUE = {("NodeConfig", "camera_rotation_xyzw")}

#: the fields each class needs besides its defaults (those without one)
REQUIRED: dict[str, dict[str, typing.Any]] = {
    "DaggerConfig": {"data": ["d.zarr"], "init": "m.safetensors", "train": "t.yaml"},
    "EvaluateConfig": {"planner": "expert"},
    "RLConfig": {"out": "o"},
    "PaperConfig": {"out": "o"},
    "RobustnessConfig": {"out": "o"},
    "Intrinsics": {"fx": 60.0, "fy": 60.0, "cx": 56.0, "cy": 32.0, "width": 112,
                   "height": 64},
}

#: classes whose every int and float field a user can set, so each must declare a domain
SETTABLE = {
    "QuadrotorConfig", "FixedWingConfig", "MPCExpertConfig", "EpisodeConfig",
    "StraightOptions", "StudentOptions", "EgoConfig", "NavRLOptions", "ShieldConfig",
    "MapConfig", "RLConfig", "PolicyConfig", "LossWeights", "TrainConfig", "CollectConfig",
    "DaggerConfig", "Recipe", "EvaluateConfig", "PaperConfig", "NodeConfig", "Conditions",
    "RobustnessConfig",
}


def _number_type(hint: typing.Any) -> type | None:
    """int or float for a field of that type (optional, or a tuple/list of it); else None."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, __import__("types").UnionType):
        kinds = {_number_type(a) for a in args if a is not type(None)} - {None}
        return kinds.pop() if len(kinds) == 1 else None
    if typing.get_origin(hint) in (tuple, list):
        return _number_type(args[0]) if args else None
    return hint if hint in (int, float) else None


#: fields whose just-inside value breaks an ordering with another field at its default
#: (p_min < p_miss, p_min < p_occ < p_max; min_speed ≤ cruise_speed ≤ max_speed; a ship
#: round within the DAgger rounds, ...): the other fields, set to keep the order
COUPLED: dict[tuple[str, str], typing.Callable[[float], dict[str, typing.Any]]] = {
    ("Recipe", "ship_round"): lambda v: {"dagger": dataclasses.replace(
        load_recipe("pilot").dagger, rounds=max(v, 1))},
    ("QuadrotorConfig", "attitude_bandwidth"): lambda v: {"position_bandwidth": min(4.0, v / 2)},
    ("QuadrotorConfig", "rate_hz"): lambda v: {"point_mass_lag_s": max(0.05, 1 / v)},
    ("FixedWingConfig", "min_speed"): lambda v: {"cruise_speed": max(v, 10.0),
                                                 "max_speed": max(v, 12.0)},
    ("FixedWingConfig", "cruise_speed"): lambda v: {"min_speed": min(v, 8.0),
                                                    "max_speed": max(v, 12.0)},
    ("FixedWingConfig", "max_speed"): lambda v: {"min_speed": min(v, 8.0),
                                                 "cruise_speed": min(v, 10.0)},
    ("MapConfig", "p_miss"): lambda v: {"p_min": v / 2},
    ("MapConfig", "p_min"): lambda v: {"p_miss": (v + 0.5) / 2},
    ("MapConfig", "p_max"): lambda v: {"p_occ": (v + 0.5) / 2},
    ("MapConfig", "p_occ"): lambda v: {"p_max": (v + 1) / 2} if v > 0.5 else {"p_min": v / 2},
}


def _values(domain: Domain, number: type) -> list[tuple[str, typing.Any, bool]]:
    """(side, value, inside) just inside and just outside each bound of ``domain`` for a
    ``number`` field: the bound itself for a closed one, a step beyond it (1 for an integer,
    1e-9 of its scale for a float) for an open one; NaN and inf for a float."""
    def step(x: float, to: float) -> float:
        if number is int:
            return x + (1 if to > x else -1)
        return x + math.copysign(max(abs(x), 1.0) * 1e-9, to - x)

    cases = []
    for side, bound, closed in (("low", domain.ge, True), ("low", domain.gt, False),
                                ("high", domain.le, True), ("high", domain.lt, False)):
        if bound is None:
            continue
        away = -math.inf if side == "low" else math.inf
        cases.append((side, number(bound if closed else step(bound, -away)), True))
        outside = math.nextafter(bound, away) if number is float and closed else \
            step(bound, away) if closed else bound
        cases.append((side, number(outside), False))
    if number is float:
        cases += [("low", math.nan, False), ("high", math.inf, False)]
    return cases


def _base(cls: type) -> typing.Any:
    """The class from its defaults (a recipe: the shipped generalist's)."""
    if cls.__name__ == "Recipe":
        return load_recipe("pilot")
    return cls(**REQUIRED.get(cls.__name__, {}))


def _with(cls: type, name: str, side: str, value: typing.Any,
          others: dict[str, typing.Any] | None = None) -> typing.Any:
    """The class from its defaults with ``name`` set to ``value`` (and ``others`` set): for
    a list or tuple, its first item at a lower bound and its last at an upper one (a band
    stays ordered)."""
    hint = typing.get_type_hints(cls)[name]
    if typing.get_origin(hint) in (tuple, list):
        items = list(getattr(_base(cls), name))
        items[0 if side == "low" else -1] = value
        value = type(getattr(_base(cls), name))(items)
    return dataclasses.replace(_base(cls), **{name: value, **(others or {})})


CASES = [(cls, name, domain) for cls in CLASSES for name, domain in domains(cls).items()]


def test_the_settable_classes_are_found_and_build_from_their_defaults():
    names = {cls.__name__ for cls in CLASSES}
    assert SETTABLE <= names, sorted(SETTABLE - names)
    for cls in CLASSES:
        _base(cls)


@pytest.mark.parametrize("cls", [c for c in CLASSES if c.__name__ in SETTABLE],
                         ids=lambda c: c.__name__)
def test_every_number_a_user_sets_declares_its_domain(cls):
    hints = typing.get_type_hints(cls)
    undeclared = [f.name for f in dataclasses.fields(cls)
                  if _number_type(hints[f.name]) and f.name not in domains(cls)
                  and (cls.__name__, f.name) not in ONE_VALUE]
    assert not undeclared, f"{cls.__name__}: {undeclared} declare no domain"


@pytest.mark.parametrize(("cls", "name", "domain"), CASES,
                         ids=[f"{c.__name__}.{n}" for c, n, _ in CASES])
def test_just_inside_is_accepted_and_just_outside_refused(cls, name, domain):
    number = _number_type(typing.get_type_hints(cls)[name])
    assert number is not None, f"{cls.__name__}.{name}: a domain on a field that is no number"
    assert domain.note or domain.kind == "definition", \
        f"{cls.__name__}.{name}: a {domain.kind} bound says why"
    assert {domain.ge, domain.gt} != {None} and {domain.le, domain.lt} != {None}, \
        f"{cls.__name__}.{name}: a finite interval (no count so large a run cannot end)"
    cases = _values(domain, number)
    assert any(not ok for _, _, ok in cases), f"{cls.__name__}.{name}: an int with no bound"
    coupled = COUPLED.get((cls.__name__, name))
    for side, value, ok in cases:
        if ok:
            _with(cls, name, side, value, coupled(value) if coupled else None)
            continue
        with pytest.raises(ConfigError, match=rf"{name}=.*outside its domain") as caught:
            _with(cls, name, side, value)
        assert "\n" not in str(caught.value)


@dataclasses.dataclass(frozen=True)
class Toy:
    speed_mps: float = bounded(3.0, gt=0, le=20, unit="m/s", note="no toy flies faster")
    count: int = bounded(1, ge=1, le=10**6, kind="definition")
    band_m: tuple[float, float] = bounded((0.0, 1.0), ge=-1, le=1, unit="m", note="a band")

    def __post_init__(self) -> None:
        check_domains(self)


def test_the_message_names_field_value_bound_and_kind():
    with pytest.raises(ConfigError) as caught:
        Toy(speed_mps=21.0)
    assert str(caught.value) == ("Toy.speed_mps=21.0 is outside its domain 0 < x ≤ 20 m/s "
                                 "(physical: no toy flies faster)")
    with pytest.raises(ConfigError, match=r"band_m=\(0\.0, 2\.0\)"):
        Toy(band_m=(0.0, 2.0))
    with pytest.raises(ConfigError, match="count=10000000000"):
        Toy(count=10**1000)  # beyond float's range: outside, not an OverflowError
    Toy(speed_mps=20.0, count=10**6, band_m=(-1.0, 1.0))


def test_a_flag_takes_its_fields_domain():
    parse = Flag(Toy, "count")
    assert parse("3") == 3 and parse.domain == domains(Toy)["count"]
    for bad in ("0", "-2", "1.5", "x"):
        with pytest.raises(argparse.ArgumentTypeError):
            parse(bad)
    speed = Flag(Toy, "speed_mps", float)
    assert speed("2.5") == 2.5
    for bad in ("nan", "inf", "0", "20.5"):
        with pytest.raises(argparse.ArgumentTypeError, match="outside"):
            speed(bad)


def test_a_flag_of_a_config_behind_a_missing_extra_parses_unchecked():
    parse = Flag("pilot.no_such_module:Config", "count")
    assert parse.domain is None and parse("0") == 0


def test_a_domain_takes_one_bound_a_side_and_a_known_kind():
    with pytest.raises(ValueError):
        Domain(ge=0, gt=0)
    with pytest.raises(ValueError):
        Domain(kind="guess")
    assert Domain(ge=1).text("N") == "1 ≤ N" and Domain().text() == "x finite"
