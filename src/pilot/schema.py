"""Schemas of the JSON documents pilot reads back: types, domains and required fields,
checked on read with one error line naming the file and the field.

A schema is a mapping of field names to :class:`Entry`; :func:`check_document` walks a
document against it (nested mappings by ``fields``, lists and mapping values by ``items``)
and raises ``error`` (a :class:`~pilot.errors.PilotError`) at the first field that is
missing, of the wrong type, not finite or outside its :class:`~pilot.domain.Domain`.
Fields the schema does not name are allowed (a newer writer may add some). Consistency
between fields (a success count at most its trials) is each document's own check, beside
its schema.
"""

from __future__ import annotations

import math
import reprlib
from dataclasses import dataclass
from typing import Any

from pilot.domain import Domain, inside
from pilot.errors import ConfigError, PilotError

_NAMES = {bool: "a boolean", int: "an integer", float: "a number", str: "a string",
          dict: "a mapping", list: "a list"}


@dataclass(frozen=True)
class Entry:
    """One field: its JSON type(s), its domain (numbers), whether it may be null or absent,
    and the schema of its items (a list's, a mapping's values) or of its fields."""

    types: tuple[type, ...]
    domain: Domain | None = None
    nullable: bool = False
    required: bool = True
    items: Entry | None = None
    fields: dict[str, Entry] | None = None
    min_items: int = 0


def number(ge: float | None = None, le: float | None = None, *, gt: float | None = None,
           nullable: bool = False, required: bool = True, unit: str = "") -> Entry:
    """A finite number (an integer is one too) in [ge, le]."""
    return Entry((float,), Domain(ge=ge, gt=gt, le=le, unit=unit, kind="definition"),
                 nullable, required)


def integer(ge: float | None = None, le: float | None = None, *, nullable: bool = False,
            required: bool = True) -> Entry:
    """An integer (not a boolean) in [ge, le]."""
    return Entry((int,), Domain(ge=ge, le=le, kind="definition"), nullable, required)


def text(nullable: bool = False, required: bool = True) -> Entry:
    return Entry((str,), None, nullable, required)


def flag(required: bool = True) -> Entry:
    return Entry((bool,), None, False, required)


def mapping(fields: dict[str, Entry] | None = None, items: Entry | None = None,
            nullable: bool = False, required: bool = True) -> Entry:
    """A mapping with the named ``fields``, or whose every value is ``items``."""
    return Entry((dict,), None, nullable, required, items, fields)


def listing(items: Entry | None = None, required: bool = True, min_items: int = 0) -> Entry:
    """A list of at least ``min_items``, each ``items``."""
    return Entry((list,), None, False, required, items, None, min_items)


def _type_ok(value: Any, types: tuple[type, ...]) -> bool:
    if isinstance(value, bool):
        return bool in types
    if isinstance(value, int) and float in types:
        return True
    return isinstance(value, types)


def _check(value: Any, entry: Entry, name: str, where: str, error: type[PilotError]) -> None:
    if value is None:
        if not entry.nullable:
            raise error(f"{where}: field {name!r} is null; it must be "
                        f"{' or '.join(_NAMES[t] for t in entry.types)}")
        return
    if not _type_ok(value, entry.types):
        raise error(f"{where}: field {name!r} must be "
                    f"{' or '.join(_NAMES[t] for t in entry.types)}, got {reprlib.repr(value)}")
    if isinstance(value, float) and not math.isfinite(value):
        raise error(f"{where}: field {name!r} is {value}, not a finite number")
    if entry.domain is not None and not inside(value, entry.domain):
        raise error(f"{where}: field {name!r}={reprlib.repr(value)} is outside "
                    f"{entry.domain.text()}")
    if isinstance(value, list) and len(value) < entry.min_items:
        raise error(f"{where}: field {name!r} holds {len(value)} items, fewer than "
                    f"{entry.min_items}")
    if entry.fields is not None:
        check_document(value, entry.fields, where, error, prefix=f"{name}.")
    if entry.items is not None:
        values = value.items() if isinstance(value, dict) else enumerate(value)
        for key, item in values:
            _check(item, entry.items, f"{name}.{key}", where, error)


def check_document(data: Any, schema: dict[str, Entry], where: str,
                   error: type[PilotError] = ConfigError, prefix: str = "") -> dict[str, Any]:
    """``data`` (a parsed JSON document) checked against ``schema``; returns it.

    Raises:
        error: ``{where}: field 'NAME' …`` for the first field missing, null where it may not
            be, of another type, not finite or outside its domain (``where``: the file).
    """
    if not isinstance(data, dict):
        raise error(f"{where}: {prefix.rstrip('.') or 'the document'} must be a mapping, got "
                    f"{type(data).__name__}")
    for name, entry in schema.items():
        if name not in data:
            if entry.required:
                raise error(f"{where}: field {prefix + name!r} is missing")
            continue
        _check(data[name], entry, prefix + name, where, error)
    return data
