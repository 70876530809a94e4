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

What a loaded scene must be (``Arena.load`` / ``Arena.from_dict``; each rule broken is one
:class:`~pilot.errors.ConfigError` naming the file and the field):

- every number finite (no ``NaN``/``Infinity``, no integer too large for a float), the
  primitives' sizes and coordinates sane (:mod:`pilot.world.primitives`: sizes in
  [1 mm, 1 km], coordinates within ±10 km), ``bounds`` a proper box (lo < hi on each axis,
  within ±10 km);
- ``start`` and ``goal`` inside ``bounds``, at least ``VEHICLE_RADIUS_M`` (the default
  vehicle's collision radius: 0.15 m quadrotor, 0.5 m fixed-wing) + ``CLEARANCE_MARGIN_M``
  (0.1 m) clear of every obstacle by the exact SDF, and the goal farther from the start
  than the default success radius (0.5 m / 3 m), so a trial is not decided before it starts;
- at most ``MAX_OBSTACLES`` = 10 000 primitives and a file of at most ``MAX_FILE_BYTES`` =
  16 MiB (checked before the primitives are built: ray casting is linear in their number,
  and a larger scene would fly for minutes per trial); no key given twice in one object.

The generated arenas (``make_arena``) keep 1 m (quadrotor) / 5 m (fixed-wing) from start and
goal by construction, so they pass the same check (:meth:`Arena.check_scene`).
"""

from __future__ import annotations

import hashlib
import json
import math
import stat
from pathlib import Path
from typing import Any

import numpy as np

from pilot.errors import ConfigError
from pilot.geometry.bounds import Bounds
from pilot.validation import check_choice, check_points, check_rays, field_number, field_vector
from pilot.world import kernels
from pilot.world.primitives import Primitive, primitive_from_dict

SCHEMA_VERSION = 1
PLATFORMS = ("quadrotor", "fixedwing")
#: the default vehicles' collision radii (m): pilot.vehicles' QuadrotorConfig/FixedWingConfig
VEHICLE_RADIUS_M = {"quadrotor": 0.15, "fixedwing": 0.5}
#: the default success radii (m): pilot.sim.episode.GOAL_TOLERANCE_M
GOAL_TOLERANCE_M = {"quadrotor": 0.5, "fixedwing": 3.0}
#: clearance beyond the vehicle radius that start and goal keep from every obstacle (m)
CLEARANCE_MARGIN_M = 0.1
MAX_OBSTACLES = 10_000
MAX_FILE_BYTES = 16 * 2**20
MAX_SEED = 2**63 - 1
MAX_START_SPEED_MPS = 10.0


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
        start_yaw: the vehicle's heading at the start (rad, world frame); None: facing the
            goal. Written to JSON only when set.
        start_speed: the quadrotor's speed along ``start_yaw`` at the start (m/s, in
            [0, ``MAX_START_SPEED_MPS``]); 0: at rest. The fixed-wing always starts at its
            cruise speed and refuses any other. Written to JSON only when not 0.

    The constructor checks each field; the scene as a whole (start and goal in bounds and
    clear, :meth:`check_scene`) is checked by ``from_dict`` and ``load``, so a test may
    still build a deliberately unflyable scene in code.
    """

    def __init__(self, platform: str, name: str, seed: int, start: np.ndarray,
                 goal: np.ndarray, bounds: Bounds, obstacles: list[Primitive],
                 start_yaw: float | None = None, start_speed: float = 0.0) -> None:
        check_choice(platform, PLATFORMS, "platform")
        self.platform, self.name, self.seed = platform, str(name), int(seed)
        self.start = field_vector(start, "start", 3)
        self.goal = field_vector(goal, "goal", 3)
        self.start_yaw = None if start_yaw is None else field_number(start_yaw, "start_yaw")
        if self.start_yaw is not None and abs(self.start_yaw) > 2 * math.pi:
            raise ConfigError(f"field 'start_yaw' must lie within ±2π rad, got {start_yaw!r}")
        self.start_speed = field_number(start_speed, "start_speed")
        if not 0.0 <= self.start_speed <= MAX_START_SPEED_MPS:
            raise ConfigError(f"field 'start_speed' must lie in [0, {MAX_START_SPEED_MPS:g}] "
                              f"m/s, got {start_speed!r}")
        if self.start_speed and platform == "fixedwing":
            raise ConfigError("field 'start_speed': the fixed-wing starts at its cruise speed")
        self.bounds = bounds
        self.obstacles = tuple(obstacles)
        n = len(self.obstacles)
        self._kinds = np.array([o.kind for o in self.obstacles], dtype=np.int64)
        self._params = np.array([o.packed() for o in self.obstacles]).reshape(
            n, kernels.PARAM_WIDTH)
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
        return kernels.sdf(p, self._kinds, self._params)

    def raycast(self, origins: np.ndarray, directions: np.ndarray,
                max_range: float = math.inf) -> np.ndarray:
        """Distance (m) along each unit ray to the first obstacle hit within ``max_range``:
        float[N], ``inf`` for none, 0 for an origin inside an obstacle."""
        o, d = check_rays(origins, directions)
        if not max_range > 0:
            raise ConfigError(f"max_range must be > 0 m, got {max_range!r}")
        return kernels.raycast(o, d, float(max_range), *self.packed)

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
                "obstacles": [o.to_dict() for o in self.obstacles],
                **({} if self.start_yaw is None else {"start_yaw": self.start_yaw}),
                **({"start_speed": self.start_speed} if self.start_speed else {})}

    @property
    def start_heading(self) -> float:
        """The heading the vehicle starts with (rad): ``start_yaw``, else toward the goal."""
        if self.start_yaw is not None:
            return self.start_yaw
        to_goal = self.goal - self.start
        return math.atan2(to_goal[1], to_goal[0])

    def check_scene(self) -> None:
        """Refuse a scene that cannot be flown fairly (one ConfigError naming the field):
        start or goal outside ``bounds``, closer than ``VEHICLE_RADIUS_M`` +
        ``CLEARANCE_MARGIN_M`` to an obstacle (exact SDF), or a goal within the default
        success radius of the start."""
        ends = np.stack([self.start, self.goal])
        inside = self.bounds.contains(ends)
        for name, point, ok in zip(("start", "goal"), ends, inside, strict=True):
            if not ok:
                raise ConfigError(f"field '{name}' {point.tolist()} lies outside the bounds "
                                  f"{self.bounds.to_dict()}")
        need = VEHICLE_RADIUS_M[self.platform] + CLEARANCE_MARGIN_M
        if self.obstacles:
            clearance = self.sdf(ends)
            for name, point, c in zip(("start", "goal"), ends, clearance, strict=True):
                if not c >= need:
                    nearest = int(np.argmin([o.sdf(point[None])[0] for o in self.obstacles]))
                    where = "inside" if c < 0 else f"{c:.3g} m from"
                    raise ConfigError(
                        f"field '{name}' {point.tolist()} lies {where} obstacles[{nearest}]; "
                        f"it must keep at least {need:g} m (the {self.platform}'s radius "
                        f"{VEHICLE_RADIUS_M[self.platform]:g} m + {CLEARANCE_MARGIN_M:g} m) "
                        f"from every obstacle")
        distance = float(np.linalg.norm(self.goal - self.start))
        if not distance > GOAL_TOLERANCE_M[self.platform]:
            raise ConfigError(f"field 'goal' is {distance:.3g} m from the start, within the "
                              f"{self.platform}'s success radius "
                              f"{GOAL_TOLERANCE_M[self.platform]:g} m")

    @classmethod
    def from_dict(cls, d: Any) -> Arena:
        """Inverse of ``to_dict``, with the checks of the module docstring; a malformed
        description raises one ConfigError naming the field."""
        if not isinstance(d, dict):
            raise ConfigError(f"an arena must be a JSON object, got {type(d).__name__}")
        if isinstance(d.get("obstacles"), list) and len(d["obstacles"]) > MAX_OBSTACLES:
            raise ConfigError(f"field 'obstacles' holds {len(d['obstacles'])} primitives; "
                              f"this pilot flies at most {MAX_OBSTACLES}")
        _check_numbers(d)
        version = d.get("schema_version", SCHEMA_VERSION)
        if version != SCHEMA_VERSION or isinstance(version, bool):
            raise ConfigError(f"field 'schema_version' is {version!r}; this pilot reads "
                              f"{SCHEMA_VERSION}")
        required = {"platform", "name", "seed", "start", "goal", "bounds", "obstacles"}
        unknown = set(d) - required - {"schema_version", "start_yaw", "start_speed"}
        if unknown:
            raise ConfigError(f"unknown field(s) {sorted(unknown)} in arena")
        missing = sorted(required - set(d))
        if missing:
            raise ConfigError(f"missing field(s) {missing} in arena")
        if not isinstance(d["platform"], str):
            raise ConfigError(f"field 'platform' must be a string, got {d['platform']!r}")
        if not isinstance(d["name"], str):
            raise ConfigError(f"field 'name' must be a string, got {d['name']!r}")
        seed = d["seed"]
        if not isinstance(seed, int) or isinstance(seed, bool) or not 0 <= seed <= MAX_SEED:
            raise ConfigError(f"field 'seed' must be an integer in [0, 2**63), got {seed!r}")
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
        arena = cls(d["platform"], d["name"], seed, d["start"], d["goal"], Bounds(**bounds),
                    obstacles, d.get("start_yaw"), d.get("start_speed", 0.0))
        arena.check_scene()
        return arena

    def save(self, path: str | Path) -> Path:
        """Write ``to_dict`` as JSON; returns the path."""
        path = Path(path)
        path.write_text(json.dumps(self.to_dict(), indent=1) + "\n")
        return path

    @classmethod
    def from_json(cls, data: str | bytes, source: str | Path = "arena") -> Arena:
        """Parse and check an arena's JSON text; errors are one ConfigError naming
        ``source`` (a file's path)."""
        if len(data) > MAX_FILE_BYTES:
            raise ConfigError(f"{source}: {len(data)} bytes; an arena file holds at most "
                              f"{MAX_FILE_BYTES} ({MAX_OBSTACLES} primitives)")
        try:
            text = data.decode("utf-8") if isinstance(data, bytes) else data
            parsed = json.loads(text, object_pairs_hook=_no_duplicate_keys)
        except _DuplicateKey as err:
            raise ConfigError(f"{source}: key {err.args[0]!r} is given twice in one "
                              f"object") from None
        except (ValueError, RecursionError) as err:  # bad UTF-8, bad JSON, a 5000-digit int
            why = "nested too deeply" if isinstance(err, RecursionError) else str(err)
            raise ConfigError(f"{source}: not a readable arena JSON file ({why})") from None
        try:
            return cls.from_dict(parsed)
        except ValueError as err:
            raise ConfigError(f"{source}: {err}") from None

    @classmethod
    def load(cls, path: str | Path) -> Arena:
        """Read an arena JSON file; a malformed file raises one ConfigError naming it."""
        return cls.load_with_digest(path)[0]

    @classmethod
    def load_with_digest(cls, path: str | Path) -> tuple[Arena, str]:
        """``load``, and the sha256 (hex) of the very bytes it parsed (what ``pilot evaluate
        --resume`` compares a scene file by)."""
        path = Path(path)
        try:
            status = path.stat()
            if not stat.S_ISREG(status.st_mode):  # a directory, /dev/zero, a FIFO
                raise ConfigError(f"{path}: not a readable arena JSON file (not a regular "
                                  f"file)")
            if status.st_size > MAX_FILE_BYTES:  # refused before it is read
                raise ConfigError(f"{path}: {status.st_size} bytes; an arena file holds at "
                                  f"most {MAX_FILE_BYTES} ({MAX_OBSTACLES} primitives)")
            with open(path, "rb") as f:
                data = f.read(MAX_FILE_BYTES + 1)  # it may grow after the stat
        except OSError as err:
            raise ConfigError(f"{path}: not a readable arena JSON file "
                              f"({err.strerror or err})") from None
        return cls.from_json(data, path), hashlib.sha256(data).hexdigest()

    def __repr__(self) -> str:
        return (f"Arena({self.platform}/{self.name}, seed={self.seed}, "
                f"{len(self.obstacles)} obstacles)")


class _DuplicateKey(Exception):
    pass


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """json ``object_pairs_hook``: a dict, or _DuplicateKey naming a key given twice."""
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def _check_numbers(tree: Any) -> None:
    """Every number in a parsed JSON tree finite and representable as a float, else one
    ConfigError naming its field (walked without recursion: a deep tree cannot overflow)."""
    stack: list[tuple[str, Any]] = [("", tree)]
    while stack:
        where, node = stack.pop()
        if isinstance(node, dict):
            stack.extend((f"{where}.{k}" if where else str(k), v) for k, v in node.items())
        elif isinstance(node, list):
            stack.extend((f"{where}[{i}]", v) for i, v in enumerate(node))
        elif isinstance(node, bool):
            continue
        elif isinstance(node, int):
            if abs(node) > 2**63:
                raise ConfigError(f"field '{where}' is out of range, got an integer of "
                                  f"{node.bit_length()} bits")
        elif isinstance(node, float) and not math.isfinite(node):
            raise ConfigError(f"field '{where}' must be finite, got {node!r}")
