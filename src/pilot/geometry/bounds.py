"""An axis-aligned world box: the arenas' flight bounds and the planners' (world frame,
metres). It lives here, below the simulated world, so that an onboard planner needs no
``pilot.world``."""

from __future__ import annotations

import reprlib
from dataclasses import dataclass

import numpy as np

from pilot.errors import ConfigError

#: the largest coordinate (m) a scene or its bounds may hold
MAX_COORDINATE_M = 10_000.0


@dataclass(frozen=True)
class Bounds:
    """An axis-aligned world box, each field a ``(lo, hi)`` pair in metres."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float]

    def __post_init__(self) -> None:
        for axis in "xyz":
            value = getattr(self, axis)
            items = list(value) if isinstance(value, (list, tuple, np.ndarray)) else None
            if items is None or len(items) != 2 or any(
                    isinstance(v, (str, bytes, bool, np.bool_)) for v in items):
                raise ConfigError(f"field 'bounds.{axis}' must be a list of 2 numbers, "
                                  f"got {reprlib.repr(value)}")
            try:
                pair = np.array(items, dtype=np.float64)
            except (TypeError, ValueError, OverflowError):
                raise ConfigError(f"field 'bounds.{axis}' must be a list of 2 numbers, "
                                  f"got {reprlib.repr(value)}") from None
            if not np.all(np.isfinite(pair)):
                raise ConfigError(f"field 'bounds.{axis}' must be a list of 2 finite "
                                  f"numbers, got {value!r}")
            if not pair[0] < pair[1]:
                raise ConfigError(f"field 'bounds.{axis}' must be [lo, hi] with lo < hi, "
                                  f"got {pair.tolist()}")
            if not np.all(np.abs(pair) <= MAX_COORDINATE_M):
                raise ConfigError(f"field 'bounds.{axis}' must lie within "
                                  f"±{MAX_COORDINATE_M:g} m of the origin, got {pair.tolist()}")
            object.__setattr__(self, axis, (float(pair[0]), float(pair[1])))

    @property
    def lo(self) -> np.ndarray:
        return np.array([self.x[0], self.y[0], self.z[0]])

    @property
    def hi(self) -> np.ndarray:
        return np.array([self.x[1], self.y[1], self.z[1]])

    def contains(self, points: np.ndarray) -> np.ndarray:
        """bool[N]: each float[N, 3] point inside the box (boundary included)."""
        p = np.asarray(points, dtype=np.float64)
        if p.ndim == 1 and p.shape == (3,):
            p = p[None]
        if p.ndim != 2 or p.shape[1] != 3:
            raise ConfigError(f"points must have shape [N, 3], got {p.shape}")
        if not np.all(np.isfinite(p)):
            raise ConfigError("points must be finite (found NaN or inf)")
        return np.all((p >= self.lo) & (p <= self.hi), axis=1)

    def to_dict(self) -> dict[str, list[float]]:
        return {"x": list(self.x), "y": list(self.y), "z": list(self.z)}
