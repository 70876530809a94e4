"""Input checks shared by every layer: one clear :class:`~pilot.errors.ConfigError` each.

:func:`coerce_options` turns ``KEY=VALUE`` options (strings from the command line, or typed
values from Python) into the fields of an options dataclass, by each field's type;
:func:`apply_sets` sets dotted ``NAME=VALUE`` overrides (``pilot train --set``) in a config's
fields by the same rules.
"""

from __future__ import annotations

import dataclasses
import math
import reprlib
import types
import typing
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from pilot.domain import domains, inside
from pilot.errors import ConfigError


def check_points(points: Any, name: str = "points") -> np.ndarray:
    """float64[N, 3] C-contiguous copy-or-view of finite points, else ValueError."""
    p = np.ascontiguousarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape == (3,):
        p = p[None]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ConfigError(f"{name} must have shape [N, 3], got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ConfigError(f"{name} must be finite (found NaN or inf)")
    return p


def check_rays(origins: Any, directions: Any) -> tuple[np.ndarray, np.ndarray]:
    """Finite float64[N, 3] origins and unit directions of equal length, else ValueError."""
    o = check_points(origins, "origins")
    d = check_points(directions, "directions")
    if d.shape != o.shape:
        raise ConfigError(f"origins {o.shape} and directions {d.shape} must match")
    norms = np.linalg.norm(d, axis=1)
    if not np.allclose(norms, 1.0, atol=1e-6):
        raise ConfigError("directions must be unit vectors")
    return o, d


def field_number(value: Any, name: str, positive: bool = False) -> float:
    """A finite float (``> 0`` when ``positive``), else ValueError naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ConfigError(f"field '{name}' must be a number, got {value!r}")
    try:
        x = float(value)
    except OverflowError:  # an int beyond float's range
        x = math.inf
    if not np.isfinite(x) or (positive and x <= 0):
        raise ConfigError(f"field '{name}' must be a finite{' positive' if positive else ''} "
                          f"number, got {reprlib.repr(value)}")
    return x


def field_vector(value: Any, name: str, length: int) -> np.ndarray:
    """A finite float[length] (read-only), else ValueError naming the field; each item a
    number (not a string or a boolean, which numpy would convert)."""
    items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else None
    if items is not None and any(isinstance(v, (str, bytes, bool, np.bool_)) for v in items):
        raise ConfigError(f"field '{name}' must be a list of {length} numbers, "
                          f"got {reprlib.repr(value)}")
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError, OverflowError):
        raise ConfigError(f"field '{name}' must be a list of {length} numbers, "
                          f"got {reprlib.repr(value)}") from None
    if v.shape != (length,) or not np.all(np.isfinite(v)):
        raise ConfigError(f"field '{name}' must be a list of {length} finite numbers, "
                          f"got {value!r}")
    v.setflags(write=False)
    return v


def check_choice(value: Any, choices: tuple[str, ...] | list[str] | dict, what: str) -> None:
    """ValueError ``unknown {what} {value!r}; choose one of: …`` unless value is a choice."""
    if value not in choices:
        raise ConfigError(f"unknown {what} {value!r}; choose one of: {', '.join(choices)}")


def check_counts(config: Any, names: tuple[str, ...], minimum: int = 1) -> None:
    """Each field ``names`` of ``config`` an integer ≥ ``minimum`` (1: positive, 0:
    non-negative), not a bool; else one ConfigError naming the field."""
    kind = "positive" if minimum == 1 else "non-negative" if minimum == 0 else f"≥ {minimum}"
    for name in names:
        value = getattr(config, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            raise ConfigError(f"{name} must be a {kind} integer, got {value!r}")


def read_config(path: Any, what: str, known: set[str],
                overrides: dict[str, Any]) -> dict[str, Any]:
    """The fields of a YAML (or JSON) config file, ``overrides`` that are not None applied;
    an unreadable file, one that is not a mapping or an unknown field is one ConfigError
    naming ``path`` (``what``: "training config", "DAgger config", …)."""
    import yaml

    path = Path(path)
    try:
        data = yaml.load(path.read_text(), Loader=_unique_keys_loader()) or {}
    except (OSError, yaml.YAMLError) as err:
        why = " ".join(str(err).split())  # YAML's messages span lines
        raise ConfigError(f"{path}: cannot read the {what} ({why})") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: a {what} is a mapping of fields")
    data.update({k: v for k, v in overrides.items() if v is not None})
    unknown = sorted(set(data) - known)
    if unknown:
        raise ConfigError(f"{path}: unknown field(s) {unknown}; known: {sorted(known)}")
    return data


def check_out_dir(out: Any, owned: Sequence[str], what: str, overwrite: bool,
                  same: bool) -> Path:
    """``out`` as a Path, if a command may write its ``what`` there: absent or empty; or
    holding only its own entries (``owned``) of the same run (``same``: the settings
    recorded there are the ones asked for) or, with ``overwrite``, of another. A file, a
    folder with anything else, or another run without ``overwrite`` is one ConfigError, and
    nothing is touched."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{out} is a file, not an output folder; choose another --out")
    held = sorted(p.name for p in out.iterdir() if not p.name.endswith(".tmp")) \
        if out.exists() else []  # a .tmp: what a stopped writer left, replaced next time
    foreign = [name for name in held if name not in owned]
    if foreign:
        raise ConfigError(f"{out} holds other files ({', '.join(foreign[:5])}); choose "
                          f"another --out")
    if held and not same and not overwrite:
        raise ConfigError(f"{out} holds {what} of other settings; pass --overwrite to "
                          f"replace it, or choose another --out")
    return out


def _unique_keys_loader() -> type:
    """yaml's SafeLoader, except that a key given twice in one mapping is an error (the
    safe loader keeps the last one silently)."""
    import yaml

    class Loader(yaml.SafeLoader):
        pass

    def mapping(loader: yaml.SafeLoader, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen = set()
        for key_node, _ in node.value:
            key = loader.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None, None, f"key {key!r} is given twice in one mapping",
                    key_node.start_mark)
            seen.add(key)
        return yaml.SafeLoader.construct_mapping(loader, node, deep)

    Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, mapping)
    return Loader


def fingerprint(config: Any, drop: tuple[str, ...]) -> dict[str, Any]:
    """A dataclass config as plain JSON data, without the fields in ``drop`` (the settings
    that do not change results): what a resumed run must match."""
    import json
    from dataclasses import asdict

    d = asdict(config)
    for key in drop:
        d.pop(key)
    return json.loads(json.dumps(d, default=str))


def check_format(path: Any, found: dict[str, Any], expected_format: str, version: int,
                 what: str, error: type[ValueError] = ValueError) -> None:
    """A file's ``format`` and ``schema_version`` entries against what this pilot reads;
    ``error`` (one line naming ``path``) when they differ."""
    if found.get("format") != expected_format:
        raise error(f"{path}: not a {what} (format {found.get('format')!r}, expected "
                    f"{expected_format!r})")
    if str(found.get("schema_version")) != str(version):
        raise error(f"{path}: {what} schema version {found.get('schema_version')!r}; this "
                    f"pilot reads version {version}")


_TYPE_NAMES = {bool: "a boolean (true/false)", int: "an integer", float: "a finite number",
               str: "a string"}


def _describe(hint: Any) -> str:
    """What a type hint asks for, in words."""
    args = typing.get_args(hint)
    if typing.get_origin(hint) in (typing.Union, types.UnionType):
        return " or ".join("none" if a is type(None) else _describe(a) for a in args)
    if typing.get_origin(hint) is tuple:
        return f"a list of {len(args)} numbers" if args[-1] is not Ellipsis else "a list"
    if typing.get_origin(hint) is list:
        return f"a list of ({_describe(args[0])})" if args else "a list"
    return _TYPE_NAMES.get(hint, getattr(hint, "__name__", str(hint)))


def _coerce(value: Any, hint: Any) -> Any:
    """``value`` as the type ``hint`` (a string is parsed), else TypeError/ValueError."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (typing.Union, types.UnionType):
        if value is None or (isinstance(value, str) and value.lower() in ("none", "null")):
            if type(None) in args:
                return None
        listed = isinstance(value, str) and value.strip().startswith("[")
        # a string that reads as a list ("[a, b]") tries the union's list types first
        for arg in sorted((a for a in args if a is not type(None)),
                          key=lambda a: not (listed and typing.get_origin(a) in (list, tuple))):
            try:
                return _coerce(value, arg)
            except (TypeError, ValueError):
                continue
        raise ValueError(value)
    if origin in (tuple, list):
        if isinstance(value, str):
            import yaml

            try:
                value = (yaml.safe_load(value) if value.strip().startswith("[")
                         else value.split(","))
            except yaml.YAMLError:
                raise ValueError(value) from None
        if not isinstance(value, (list, tuple)):
            raise TypeError(value)
        if origin is list:
            args = (args[0], Ellipsis) if args else (Any, Ellipsis)
        items = args if args[-1] is not Ellipsis else (args[0],) * len(value)
        if len(items) != len(value):
            raise ValueError(value)
        coerced = [_coerce(v, a) for v, a in zip(value, items, strict=True)]
        return coerced if origin is list else tuple(coerced)
    if hint is bool:
        if isinstance(value, (bool, np.bool_)):
            return bool(value)
        words = {"true": True, "yes": True, "1": True, "false": False, "no": False, "0": False}
        if isinstance(value, str) and value.lower() in words:
            return words[value.lower()]
        raise TypeError(value)
    if hint is int:
        if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
            return int(value)
        if isinstance(value, str):
            return int(value.strip())
        raise TypeError(value)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, (int, float, np.number, str)):
            raise TypeError(value)
        x = float(value)  # an int beyond float's range raises OverflowError: refused
        if not math.isfinite(x):
            raise ValueError(value)
        return x
    if hint is str:
        if not isinstance(value, str):
            raise TypeError(value)
        return value
    if (hint is dict or origin is dict) and not isinstance(value, dict):
        raise TypeError(value)
    if dataclasses.is_dataclass(hint) and not isinstance(value, (hint, dict)):
        raise TypeError(value)
    return value


def coerce_options(options_type: type, options: dict[str, Any], what: str) -> dict[str, Any]:
    """``options`` checked against the fields of the dataclass ``options_type`` and coerced
    to their types (``"0.5"`` → 0.5 for a float field, ``"none"`` → None where allowed).

    Raises:
        ConfigError: an unknown key (the message lists the known ones), a value of the
            wrong type, NaN or inf (the message names the option, the type it wants and the
            value given), or one outside the field's declared domain (:mod:`pilot.domain`).
    """
    known = {f.name: f for f in dataclasses.fields(options_type)}
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ConfigError(f"{what} has no option {unknown[0]!r}; it takes: "
                          f"{', '.join(known) or 'none'}")
    hints = typing.get_type_hints(options_type)
    declared = domains(options_type)
    coerced = {}
    for key, value in options.items():
        try:
            coerced[key] = _coerce(value, hints[key])
        except (TypeError, ValueError, OverflowError):
            raise ConfigError(f"{what} option {key!r} wants {_describe(hints[key])}, got "
                              f"{reprlib.repr(value)}") from None
        if key in declared and not inside(coerced[key], declared[key]):
            raise ConfigError(f"{what} option {key}={reprlib.repr(coerced[key])} is outside "
                              f"its domain {declared[key].describe()}")
    return coerced


def make_options(options_type: type, options: dict[str, Any], what: str) -> Any:
    """The dataclass ``options_type`` built from :func:`coerce_options` (its own checks run
    in ``__post_init__``)."""
    return options_type(**coerce_options(options_type, options, what))


def parse_sets(pairs: Sequence[str]) -> list[tuple[list[str], str]]:
    """``--set NAME=VALUE`` pairs → (the dotted name's parts, the value as given); a pair
    without ``=`` or a name, or a name given twice, is a ConfigError."""
    parsed, seen = [], set()
    for pair in pairs:
        name, sep, value = pair.partition("=")
        name = name.strip()
        parts = name.split(".")
        if not sep or not all(parts):
            raise ConfigError(f"--set expects NAME=VALUE (NAME dotted, e.g. "
                              f"policy.encoder_width=32), got {pair!r}")
        if name in seen:
            raise ConfigError(f"--set {name} is given twice")
        seen.add(name)
        parsed.append((parts, value))
    return parsed


def _nested_type(hint: Any) -> Any:
    """What a dotted name can descend into through a field of type ``hint``: a dataclass,
    ``("list", dataclass)`` for a list of them, ``dict`` for a mapping; else None."""
    union = typing.get_origin(hint) in (typing.Union, types.UnionType)
    for arg in typing.get_args(hint) if union else (hint,):
        if dataclasses.is_dataclass(arg):
            return arg
        inner = typing.get_args(arg)
        if typing.get_origin(arg) is list and inner and dataclasses.is_dataclass(inner[0]):
            return ("list", inner[0])
        if typing.get_origin(arg) is dict or arg is dict:
            return dict
    return None


def _as_fields(value: Any) -> Any:
    """A nested config value as a mutable mapping of its fields (a dataclass instance), or
    as it is."""
    if dataclasses.is_dataclass(value):
        return {f.name: getattr(value, f.name) for f in dataclasses.fields(value)}
    return dict(value) if isinstance(value, dict) else value


def apply_sets(config_type: type, data: dict[str, Any], pairs: Sequence[str],
               what: str) -> dict[str, Any]:
    """A copy of ``data`` (the fields of the dataclass ``config_type`` as a config file holds
    them) with each ``NAME=VALUE`` of ``pairs`` set, coerced by the field's type as
    :func:`coerce_options` does (bool, int, float, str, ``none`` where optional, lists as
    ``[a, b]``). A dotted name descends into a nested dataclass field
    (``policy.encoder_width``), a list of them by index (``collect.0.episodes``) or a
    mapping (``episode.vehicle.mode``; the value read as YAML). A field's declared domain
    (:mod:`pilot.domain`) is checked here; the config's other checks run when it is built.

    Raises:
        ConfigError: a malformed pair, an unknown name (the message lists the known ones at
            that level) or a value of the wrong type; each names ``what`` and the name.
    """
    import copy

    import yaml

    out = copy.deepcopy(data)
    for parts, raw in parse_sets(pairs):
        target, kind, i = out, config_type, 0
        while True:
            part, name = parts[i], ".".join(parts[:i + 1])
            hints = typing.get_type_hints(kind) if kind is not dict else None
            if hints is not None and part not in hints:
                raise ConfigError(f"{what} has no field {name!r}; it takes: "
                                  f"{', '.join(hints)}")
            if i == len(parts) - 1:
                try:
                    target[part] = _coerce(raw, hints[part]) if hints else yaml.safe_load(raw)
                except (TypeError, ValueError, OverflowError, yaml.YAMLError):
                    wants = _describe(hints[part]) if hints else "a YAML value"
                    raise ConfigError(f"{what}: --set {name} wants {wants}, got "
                                      f"{reprlib.repr(raw)}") from None
                domain = domains(kind).get(part) if hints else None
                if domain is not None and not inside(target[part], domain):
                    raise ConfigError(f"{what}: --set {name}={raw} is outside its domain "
                                      f"{domain.describe()}")
                break
            nested = _nested_type(hints[part]) if hints else dict
            if nested is None:
                raise ConfigError(f"{what}: {name} has no fields; give --set {name}=VALUE")
            current = target.get(part)
            if current is None and type(None) in typing.get_args(hints[part] if hints else dict):
                raise ConfigError(f"{what} has no {name} (it is none); --set cannot make one")
            child = target[part] = _as_fields(current if current is not None else {})
            if isinstance(nested, tuple):  # a list of dataclasses: an index, then a field
                index = parts[i + 1]
                if not (index.isdigit() and int(index) < len(child) and i + 2 < len(parts)):
                    raise ConfigError(f"{what}: --set {name}.INDEX.FIELD=VALUE takes an "
                                      f"index below {len(child)}, got {'.'.join(parts)!r}")
                child[int(index)] = _as_fields(child[int(index)])
                child = child[int(index)]
                nested, i = nested[1], i + 1
            target, kind, i = child, nested, i + 1
    return out


#: fields of experiments that were removed from the package (lab/narrow-gap/code/README.md),
#: with the value that leaves the network as it is without them: a stored config (a
#: checkpoint's, a run's) that carries one at this value loads; any other value is refused
RETIRED: dict[str, dict[str, Any]] = {
    "policy": {"encoder_columns": 1, "opening_head": False},
    "train": {"opening_targets": None},
}


def drop_retired(part: str, d: dict[str, Any], where: str) -> dict[str, Any]:
    """``d`` (the ``part`` "policy" or "train" of a stored config) without the
    :data:`RETIRED` fields at their neutral values; ConfigError naming ``where`` for one at
    another value (a model of a removed experiment)."""
    out = dict(d)
    for name, neutral in RETIRED[part].items():
        if name in out and out.pop(name) != neutral:
            raise ConfigError(f"{where}: {name}={d[name]!r} is a removed experiment "
                              f"(lab/narrow-gap/code); this pilot builds {name}={neutral!r} only")
    return out
