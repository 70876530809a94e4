"""The declared domain of every number a user can set: its bounds, its unit and why.

A field of a config or options dataclass declares its domain beside its type with
:func:`bounded` (dataclass field metadata; no validation library, so the core install stays
numpy + scipy + osqp + onnxruntime)::

    max_speed: float = bounded(3.0, gt=0, le=20, unit="m/s", kind="physical",
                               note="no quadrotor here flies faster")

and its ``__post_init__`` calls :func:`check_domains`. A number outside gives one
:class:`~pilot.errors.ConfigError` naming the field, the value and the bound; NaN and ±inf
are outside every domain. Optional fields (``None``) are not checked; a list or tuple is
checked item by item. ``kind`` says what the bound is: ``physical`` (what the vehicle, the
sensor or the world can be), ``computational`` (what fits in memory or time, what the code
supports) or ``definition`` (a probability lies in [0, 1], a count is not negative).

``pilot.validation.coerce_options`` and ``apply_sets`` apply the same domains to
``KEY=VALUE`` options and ``--set`` overrides, the CLI's numeric flags take theirs from the
config field they set (:class:`Flag`), and ``docs/domains.md`` is generated from the
declarations (``python tools/tables.py``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import reprlib
from typing import Any

from pilot.errors import ConfigError

KINDS = ("physical", "computational", "definition")
#: the largest root seed: torch's manual_seed and the stores' int64 seed arrays take
#: 2^63 − 1, and trial (episode) i of a run flies SEED + i, so a run of up to 2^62 trials
#: stays inside
MAX_SEED = 2**62 - 1


@dataclasses.dataclass(frozen=True)
class Domain:
    """The closed or open interval a number lies in, with its unit and the bound's kind.

    ``ge``/``gt`` is the lower bound (inclusive/exclusive), ``le``/``lt`` the upper; None: no
    bound on that side (the number must still be finite).
    """

    ge: float | None = None
    gt: float | None = None
    le: float | None = None
    lt: float | None = None
    unit: str = ""
    kind: str = "physical"
    note: str = ""

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"domain kind {self.kind!r} is not one of {KINDS}")
        if (self.ge is not None and self.gt is not None) or \
                (self.le is not None and self.lt is not None):
            raise ValueError("a domain takes one lower and one upper bound")

    def contains(self, x: float) -> bool:
        """Whether the finite number ``x`` lies in the interval (NaN and ±inf never do; an
        int is compared exactly, however large)."""
        if not isinstance(x, int) and not math.isfinite(x):
            return False
        return ((self.ge is None or x >= self.ge) and (self.gt is None or x > self.gt)
                and (self.le is None or x <= self.le) and (self.lt is None or x < self.lt))

    def text(self, name: str = "x") -> str:
        """The interval in words, e.g. ``0 < x ≤ 20 m/s`` or ``x ≥ 1``."""
        low = (f"{_num(self.ge)} ≤ " if self.ge is not None
               else f"{_num(self.gt)} < " if self.gt is not None else "")
        high = (f" ≤ {_num(self.le)}" if self.le is not None
                else f" < {_num(self.lt)}" if self.lt is not None else "")
        body = f"{low}{name}{high}" if (low or high) else f"{name} finite"
        return f"{body} {self.unit}".rstrip()

    def describe(self) -> str:
        """The interval, its kind and its note: what an error and the docs say."""
        why = f"{self.kind}: {self.note}" if self.note else self.kind
        return f"{self.text()} ({why})"


def _num(x: float) -> str:
    """A bound as written in the docs: an integer without a point, powers of two named."""
    if float(x).is_integer():
        n = int(x)
        if abs(n) >= 2**20 and (abs(n) + 1) & abs(n) == 0:
            return f"2^{(abs(n) + 1).bit_length() - 1} − 1"
        return str(n)
    return f"{x:g}"


def bounded(default: Any = dataclasses.MISSING, *, ge: float | None = None,
            gt: float | None = None, le: float | None = None, lt: float | None = None,
            unit: str = "", kind: str = "physical", note: str = "",
            default_factory: Any = dataclasses.MISSING) -> Any:
    """A dataclass field whose numbers (the value, or each item of a list/tuple) must lie in
    the declared :class:`Domain`."""
    domain = Domain(ge=ge, gt=gt, le=le, lt=lt, unit=unit, kind=kind, note=note)
    return dataclasses.field(default=default, default_factory=default_factory,
                             metadata={"domain": domain})


def domain_of(field: dataclasses.Field) -> Domain | None:
    """The domain a field declares, or None."""
    return field.metadata.get("domain")


def domains(config_type: type) -> dict[str, Domain]:
    """Each field of the dataclass ``config_type`` that declares a domain, by name."""
    return {f.name: d for f in dataclasses.fields(config_type)
            if (d := domain_of(f)) is not None}


def inside(value: Any, domain: Domain) -> bool:
    """Whether each number of ``value`` (a number, or a list/tuple of them; None and
    non-numbers pass: a type error is the coercion's to report) lies in ``domain``."""
    if value is None:
        return True
    for item in value if isinstance(value, (list, tuple)) else (value,):
        numeric = isinstance(item, (int, float)) or hasattr(item, "__float__")  # numpy too
        if isinstance(item, bool) or not numeric:
            continue
        number = int(item) if isinstance(item, int) else float(item)
        if not domain.contains(number):
            return False
    return True


def check_value(value: Any, domain: Domain, name: str) -> None:
    """ConfigError ``{name}={value} is outside its domain …`` unless :func:`inside`."""
    if not inside(value, domain):
        raise ConfigError(f"{name}={reprlib.repr(value)} is outside its domain "
                          f"{domain.describe()}")


def check_domains(config: Any, what: str | None = None) -> None:
    """Each declared field of the dataclass instance ``config`` inside its domain, and each
    text field (``str``) a string (``out``, a path, a non-empty one); else one ConfigError
    naming ``what.field`` (``what`` defaults to the class name)."""
    what = what or type(config).__name__
    for field in dataclasses.fields(config):
        domain = domain_of(field)
        value = getattr(config, field.name)
        if domain is not None:
            check_value(value, domain, f"{what}.{field.name}")
        elif field.type in ("str", str) and not isinstance(value, str):
            raise ConfigError(f"{what}.{field.name} must be a string, got "
                              f"{reprlib.repr(value)}")
        if field.name == "out" and isinstance(value, str) and not value.strip():
            raise ConfigError(f"{what}.out must name a folder, got {value!r}")


class Flag:
    """An argparse ``type=`` for a CLI flag that sets the field ``name`` of a config: the
    string parsed as ``number`` and checked against the field's domain, so a value outside
    is argparse's one-line error (``pilot: error: … argument --trials: …``, exit 2).

    ``config`` is the dataclass, ``"module:Class"`` or, for a flag that sets no config
    field, a :class:`Domain` itself. A command whose config needs an extra
    (torch, cyclonedds) does not import it until the flag is parsed or its help shown, and
    where the extra is missing the number is parsed unchecked (the command then refuses for
    the missing extra).
    """

    def __init__(self, config: type | str | Domain, name: str = "", number: type = int
                 ) -> None:
        self.config, self.name, self.number = config, name, number
        self.__name__ = number.__name__  # argparse names the type in its messages

    @functools.cached_property
    def domain(self) -> Domain | None:
        config = self.config
        if isinstance(config, Domain):
            return config
        if isinstance(config, str):
            import importlib

            module, _, cls = config.partition(":")
            try:
                config = getattr(importlib.import_module(module), cls)
            except ImportError:
                return None
        return domains(config)[self.name]

    def __call__(self, text: str) -> Any:
        import argparse

        try:
            value = self.number(text)
        except ValueError:
            wants = "an integer" if self.number is int else "a number"
            raise argparse.ArgumentTypeError(f"wants {wants}, got {text!r}") from None
        if self.domain is not None and not inside(value, self.domain):
            raise argparse.ArgumentTypeError(f"{text} is outside {self.domain.describe()}")
        return value


def declared_classes() -> list[type]:
    """Every dataclass of the ``pilot`` package that declares a domain on a field, by module
    and name (imports every module: for the docs and the tests, not for a flight)."""
    import importlib
    import pkgutil

    import pilot

    found = []
    for info in pkgutil.walk_packages(pilot.__path__, "pilot."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for value in vars(module).values():
            if (isinstance(value, type) and dataclasses.is_dataclass(value)
                    and value.__module__ == info.name and domains(value)):
                found.append(value)
    return sorted(found, key=lambda c: (c.__module__, c.__name__))
