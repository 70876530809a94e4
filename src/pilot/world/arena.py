"""The :class:`Arena`: start, goal, bounds and obstacles, with exact queries and a JSON form.

JSON schema (``Arena.to_dict``; hand-editable)::

    {"schema_version": 1, "platform": "quadrotor", "name": "dense", "seed": 0,
     "start": [x, y, z], "goal": [x, y, z],
     "bounds": {"x": [lo, hi], "y": [lo, hi], "z": [lo, hi]},
     "obstacles": [{"type": "cylinder", "center": [x, y, z], "axis": [ax, ay, az],
                    "radius": r, "height": h},
                   {"type": "box", "center": [x, y, z], "size": [sx, sy, sz], "yaw": psi}]}

World frame, metres, radians. ``bounds`` is the region the vehicle must stay in (for the
quadrotor its z range is the flight band). A wall with an opening is stored as its boxes.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import ConfigError
from pilot.validation import check_choice, check_points, check_rays, field_vector
from pilot.world import kernels
from pilot.world.primitives import Primitive, primitive_from_dict

SCHEMA_VERSION = 1
PLATFORMS = ("quadrotor", "fixedwing")


@dataclass(frozen=True)
class Bounds:
    """An axis-aligned world box, each field a ``(lo, hi)`` pair in metres."""

    x: tuple[float, float]
    y: tuple[float, float]
    z: tuple[float, float]

    def __post_init__(self) -> None:
        for axis in "xyz":
            pair = field_vector(getattr(self, axis), f"bounds.{axis}", 2)
            if not pair[0] < pair[1]:
                raise ConfigError(f"field 'bounds.{axis}' must be [lo, hi] with lo < hi, "
                                  f"got {pair.tolist()}")
            object.__setattr__(self, axis, (float(pair[0]), float(pair[1])))

    @property
    def lo(self) -> np.ndarray:
        return np.array([self.x[0], self.y[0], self.z[0]])

    @property
    def hi(self) -> np.ndarray:
        return np.array([self.x[1], self.y[1], self.z[1]])

    def contains(self, points: np.ndarray) -> np.ndarray:
        """bool[N]: each float[N, 3] point inside the box (boundary included)."""
        p = check_points(points)
        return np.all((p >= self.lo) & (p <= self.hi), axis=1)

    def to_dict(self) -> dict[str, list[float]]:
        return {"x": list(self.x), "y": list(self.y), "z": list(self.z)}


class Arena:
    """A scene to fly in: a pure function of (platform, name, seed) via ``make_arena``, or
    loaded from JSON.

    Attributes:
        platform: ``quadrotor`` or ``fixedwing``.
        name: arena name (``dense``, ``narrow_gap``, …, or any string for a custom scene).
        seed: the seed it was generated from.
        start, goal: float[3] world positions (m).
        bounds: the region the vehicle must stay in.
        obstacles: the primitives.
    """

    def __init__(self, platform: str, name: str, seed: int, start: np.ndarray,
                 goal: np.ndarray, bounds: Bounds, obstacles: list[Primitive]) -> None:
        check_choice(platform, PLATFORMS, "platform")
        self.platform, self.name, self.seed = platform, str(name), int(seed)
        self.start = field_vector(start, "start", 3)
        self.goal = field_vector(goal, "goal", 3)
        self.bounds = bounds
        self.obstacles = tuple(obstacles)
        n = len(self.obstacles)
        self._kinds = np.array([o.kind for o in self.obstacles], dtype=np.int64)
        self._params = np.array([o.packed() for o in self.obstacles]).reshape(n, 8)
        boxes = [o.aabb() for o in self.obstacles]
        self._lo = np.array([b[0] for b in boxes]).reshape(n, 3)
        self._hi = np.array([b[1] for b in boxes]).reshape(n, 3)

    @property
    def packed(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(kinds int64[N], params float64[N, 8], aabb lo float64[N, 3], hi float64[N, 3])."""
        return self._kinds, self._params, self._lo, self._hi

    def sdf(self, points: np.ndarray) -> np.ndarray:
        """Signed distance (m) of float[N, 3] world points to the nearest obstacle surface:
        float[N], negative inside, ``inf`` in an arena without obstacles."""
        p = check_points(points)
        kernel = kernels.sdf_parallel if len(p) >= kernels.PARALLEL_MIN_POINTS else \
            kernels.sdf_serial
        return kernel(p, self._kinds, self._params)

    def raycast(self, origins: np.ndarray, directions: np.ndarray,
                max_range: float = math.inf) -> np.ndarray:
        """Distance (m) along each unit ray to the first obstacle hit within ``max_range``:
        float[N], ``inf`` for none, 0 for an origin inside an obstacle."""
        o, d = check_rays(origins, directions)
        if not max_range > 0:
            raise ConfigError(f"max_range must be > 0 m, got {max_range!r}")
        return kernels.raycast_rays(o, d, float(max_range), *self.packed)

    def surface_points(self, spacing_m: float) -> np.ndarray:
        """Privileged point cloud: float[N, 3] points on every obstacle surface, each surface
        point within ``spacing_m`` of one of them."""
        if not self.obstacles:
            return np.zeros((0, 3))
        return np.concatenate([o.surface_points(spacing_m) for o in self.obstacles])

    def to_dict(self) -> dict[str, Any]:
        return {"schema_version": SCHEMA_VERSION, "platform": self.platform,
                "name": self.name, "seed": self.seed, "start": self.start.tolist(),
                "goal": self.goal.tolist(), "bounds": self.bounds.to_dict(),
                "obstacles": [o.to_dict() for o in self.obstacles]}

    @classmethod
    def from_dict(cls, d: Any) -> Arena:
        """Inverse of ``to_dict``; a malformed description raises one ValueError naming the
        field."""
        if not isinstance(d, dict):
            raise ConfigError(f"an arena must be a JSON object, got {type(d).__name__}")
        version = d.get("schema_version", SCHEMA_VERSION)
        if version != SCHEMA_VERSION:
            raise ConfigError(f"field 'schema_version' is {version!r}; this pilot reads "
                              f"{SCHEMA_VERSION}")
        known = {"schema_version", "platform", "name", "seed", "start", "goal", "bounds",
                 "obstacles"}
        if set(d) - known:
            raise ConfigError(f"unknown field(s) {sorted(set(d) - known)} in arena")
        missing = sorted(known - {"schema_version"} - set(d))
        if missing:
            raise ConfigError(f"missing field(s) {missing} in arena")
        if not isinstance(d["seed"], int) or isinstance(d["seed"], bool):
            raise ConfigError(f"field 'seed' must be an integer, got {d['seed']!r}")
        bounds = d["bounds"]
        if not isinstance(bounds, dict) or set(bounds) != {"x", "y", "z"}:
            raise ConfigError("field 'bounds' must be an object with keys x, y, z")
        if not isinstance(d["obstacles"], list):
            raise ConfigError("field 'obstacles' must be a list")
        obstacles = []
        for i, item in enumerate(d["obstacles"]):
            try:
                obstacles.append(primitive_from_dict(item))
            except ValueError as err:
                raise ConfigError(f"obstacles[{i}]: {err}") from None
        return cls(d["platform"], d["name"], d["seed"], d["start"], d["goal"],
                   Bounds(**bounds), obstacles)

    def save(self, path: str | Path) -> Path:
        """Write ``to_dict`` as JSON; returns the path."""
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        return path

    @classmethod
    def load(cls, path: str | Path) -> Arena:
        """Read an arena JSON file; a malformed file raises one ValueError naming it."""
        path = Path(path)
        try:
            data = json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise ConfigError(f"{path}: not a readable arena JSON file ({err})") from None
        try:
            return cls.from_dict(data)
        except ValueError as err:
            raise ConfigError(f"{path}: {err}") from None

    def __repr__(self) -> str:
        return (f"Arena({self.platform}/{self.name}, seed={self.seed}, "
                f"{len(self.obstacles)} obstacles)")
