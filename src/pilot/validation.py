"""Input checks shared by the world and the sensors: one clear ``ValueError`` each."""

from __future__ import annotations

from typing import Any

import numpy as np


def check_points(points: Any, name: str = "points") -> np.ndarray:
    """float64[N, 3] C-contiguous copy-or-view of finite points, else ValueError."""
    p = np.ascontiguousarray(points, dtype=np.float64)
    if p.ndim == 1 and p.shape == (3,):
        p = p[None]
    if p.ndim != 2 or p.shape[1] != 3:
        raise ValueError(f"{name} must have shape [N, 3], got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite (found NaN or inf)")
    return p


def check_rays(origins: Any, directions: Any) -> tuple[np.ndarray, np.ndarray]:
    """Finite float64[N, 3] origins and unit directions of equal length, else ValueError."""
    o = check_points(origins, "origins")
    d = check_points(directions, "directions")
    if d.shape != o.shape:
        raise ValueError(f"origins {o.shape} and directions {d.shape} must match")
    norms = np.linalg.norm(d, axis=1)
    if not np.allclose(norms, 1.0, atol=1e-6):
        raise ValueError("directions must be unit vectors")
    return o, d


def field_number(value: Any, name: str, positive: bool = False) -> float:
    """A finite float (``> 0`` when ``positive``), else ValueError naming the field."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"field '{name}' must be a number, got {value!r}")
    x = float(value)
    if not np.isfinite(x) or (positive and x <= 0):
        raise ValueError(f"field '{name}' must be a finite{' positive' if positive else ''} "
                         f"number, got {value!r}")
    return x


def field_vector(value: Any, name: str, length: int) -> np.ndarray:
    """A finite float[length] (read-only), else ValueError naming the field."""
    try:
        v = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"field '{name}' must be a list of {length} numbers, "
                         f"got {value!r}") from None
    if v.shape != (length,) or not np.all(np.isfinite(v)):
        raise ValueError(f"field '{name}' must be a list of {length} finite numbers, "
                         f"got {value!r}")
    v.setflags(write=False)
    return v


def check_choice(value: Any, choices: tuple[str, ...] | list[str] | dict, what: str) -> None:
    """ValueError ``unknown {what} {value!r}; choose one of: …`` unless value is a choice."""
    if value not in choices:
        raise ValueError(f"unknown {what} {value!r}; choose one of: {', '.join(choices)}")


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
