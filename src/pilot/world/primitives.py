"""Obstacle primitives: finite cylinders (any axis) and boxes (any orientation).

Each primitive gives an exact signed distance (negative inside), an exact ray intersection
and a surface point cloud at a chosen spacing (the expert's privileged map). World frame,
metres. The numerics live in :mod:`pilot.world.kernels`; :class:`pilot.world.Arena` packs
many primitives into one call.

Sane sizes (checked on creation, so a loaded file and a generated arena obey the same rule):
every size — a cylinder's radius and height, a box's edges — lies in
[``MIN_SIZE_M``, ``MAX_SIZE_M``] = [1 mm, 1 km], every centre coordinate within
±``MAX_COORDINATE_M`` = 10 km of the origin, a cylinder's axis a finite non-zero vector
(normalised) and a box's yaw, pitch and roll within ±``MAX_YAW_RAD`` = 1000 rad; anything
else is one
:class:`~pilot.errors.ConfigError` naming the field.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from pilot.errors import ConfigError
from pilot.geometry.bounds import MAX_COORDINATE_M
from pilot.validation import check_points, check_rays, field_number, field_vector
from pilot.world import kernels

MIN_SIZE_M = 1e-3
MAX_SIZE_M = 1000.0
MAX_YAW_RAD = 1000.0  # beyond this cos/sin lose precision for nothing


def _size(value: Any, name: str) -> float:
    """A size (m) in [MIN_SIZE_M, MAX_SIZE_M], else ConfigError naming the field."""
    x = field_number(value, name, positive=True)
    if not MIN_SIZE_M <= x <= MAX_SIZE_M:
        raise ConfigError(f"field '{name}' must be between {MIN_SIZE_M:g} m and "
                          f"{MAX_SIZE_M:g} m, got {value!r}")
    return x


def _sizes(value: Any, name: str) -> np.ndarray:
    """float[3] sizes (m), each in [MIN_SIZE_M, MAX_SIZE_M] (read-only)."""
    v = field_vector(value, name, 3)
    if not np.all((v >= MIN_SIZE_M) & (v <= MAX_SIZE_M)):
        raise ConfigError(f"field '{name}' must hold sizes between {MIN_SIZE_M:g} m and "
                          f"{MAX_SIZE_M:g} m, got {v.tolist()}")
    return v


def _position(value: Any, name: str) -> np.ndarray:
    """float[3] world point (m) within ±MAX_COORDINATE_M of the origin (read-only)."""
    v = field_vector(value, name, 3)
    if not np.all(np.abs(v) <= MAX_COORDINATE_M):
        raise ConfigError(f"field '{name}' must lie within ±{MAX_COORDINATE_M:g} m of the "
                          f"origin, got {v.tolist()}")
    return v


def _direction(value: Any, name: str) -> np.ndarray:
    """A unit float[3] from a finite non-zero vector (scaled first, so neither a huge nor a
    tiny vector overflows or vanishes). A vector already unit to 1e-12 is kept as given:
    dividing by its norm again can move a last bit, and a saved axis must reload bit for
    bit."""
    v = field_vector(value, name, 3)
    scale = np.max(np.abs(v))
    if not scale > 0:
        raise ConfigError(f"field '{name}' must be a non-zero vector, got {v.tolist()}")
    with np.errstate(over="ignore", under="ignore"):
        norm = np.linalg.norm(v)
    if not (np.isfinite(norm) and norm > 1e-150):  # rescaled only when the norm would
        v = v / scale  # overflow or underflow, so a saved unit axis reloads bit for bit
        norm = np.linalg.norm(v)
    if abs(norm - 1.0) > 1e-12:
        v = v / norm
    v.setflags(write=False)
    return v


def _orthonormal_pair(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors perpendicular to ``axis`` and to each other."""
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(axis, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(axis, e1)


def _grid(extent_m: float, spacing_m: float) -> np.ndarray:
    """Evenly spaced offsets covering ``[-extent/2, extent/2]`` with gaps ≤ spacing."""
    count = max(2, math.ceil(extent_m / spacing_m) + 1)
    return np.linspace(-extent_m / 2, extent_m / 2, count)


def _check_spacing(spacing_m: float) -> float:
    if not np.isfinite(spacing_m) or spacing_m <= 0:
        raise ConfigError(f"surface spacing must be > 0 m, got {spacing_m!r}")
    return float(spacing_m)


class Primitive(ABC):
    """An obstacle shape: exact queries through the packed kernel parameters."""

    kind: ClassVar[int]
    type_name: ClassVar[str]

    @abstractmethod
    def packed(self) -> np.ndarray:
        """float64[PARAM_WIDTH] kernel parameters (see :mod:`pilot.world.kernels`)."""

    @abstractmethod
    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned bounding box: (lo float[3], hi float[3]) in metres."""

    @abstractmethod
    def surface_points(self, spacing_m: float) -> np.ndarray:
        """float[N, 3] points on the surface; every surface point lies within ``spacing_m``
        of one of them."""

    @abstractmethod
    def to_dict(self) -> dict[str, Any]:
        """The JSON form (see :mod:`pilot.world.arena`)."""

    def _arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        lo, hi = self.aabb()
        return (np.array([self.kind], dtype=np.int64), self.packed()[None], lo[None], hi[None])

    def sdf(self, points: np.ndarray) -> np.ndarray:
        """Signed distance of float[N, 3] points: float[N] metres, negative inside."""
        kinds, params, _, _ = self._arrays()
        return kernels.sdf_serial(check_points(points), kinds, params)

    def raycast(self, origins: np.ndarray, directions: np.ndarray,
                max_range: float = math.inf) -> np.ndarray:
        """Distance along each unit ray to the surface: float[N] (0 from inside, inf: none)."""
        origins, directions = check_rays(origins, directions)
        return kernels.raycast(origins, directions, float(max_range), *self._arrays())


@dataclass(frozen=True, eq=False)
class Cylinder(Primitive):
    """A finite capped cylinder.

    Attributes:
        center: float[3] midpoint of the axis segment (m, world).
        axis: float[3] unit axis direction (normalised on creation).
        radius: m.
        height: length along the axis (m).
    """

    center: np.ndarray
    axis: np.ndarray
    radius: float
    height: float

    kind: ClassVar[int] = kernels.CYLINDER
    type_name: ClassVar[str] = "cylinder"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _position(self.center, "center"))
        object.__setattr__(self, "axis", _direction(self.axis, "axis"))
        object.__setattr__(self, "radius", _size(self.radius, "radius"))
        object.__setattr__(self, "height", _size(self.height, "height"))

    def packed(self) -> np.ndarray:
        prm = np.zeros(kernels.PARAM_WIDTH)
        prm[:8] = [*self.center, *self.axis, self.radius, self.height / 2]
        return prm

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        extent = (np.abs(self.axis) * self.height / 2
                  + self.radius * np.sqrt(np.clip(1.0 - self.axis**2, 0.0, 1.0)))
        return self.center - extent, self.center + extent

    def surface_points(self, spacing_m: float) -> np.ndarray:
        spacing_m = _check_spacing(spacing_m)
        e1, e2 = _orthonormal_pair(self.axis)

        def ring(radius: float) -> np.ndarray:  # float[K, 3] offsets around the axis
            count = max(3, math.ceil(2 * math.pi * radius / spacing_m))
            theta = np.arange(count) * (2 * math.pi / count)
            return radius * (np.cos(theta)[:, None] * e1 + np.sin(theta)[:, None] * e2)

        along = _grid(self.height, spacing_m)
        side = (along[:, None, None] * self.axis + ring(self.radius)[None]).reshape(-1, 3)
        n_rings = math.ceil(self.radius / spacing_m)
        disc = np.concatenate([np.zeros((1, 3))]
                              + [ring(self.radius * k / n_rings) for k in range(1, n_rings)])
        caps = np.concatenate([disc + s * self.height / 2 * self.axis for s in (-1.0, 1.0)])
        return self.center + np.concatenate([side, caps])

    def to_dict(self) -> dict[str, Any]:
        return {"type": "cylinder", "center": self.center.tolist(), "axis": self.axis.tolist(),
                "radius": self.radius, "height": self.height}


@dataclass(frozen=True, eq=False)
class Box(Primitive):
    """A box of any orientation: plates, fences, beams, blocks and overhangs, the arenas'
    cubes and walls (yawed only).

    Attributes:
        center: float[3] (m, world).
        size: float[3] full edge lengths along the box's own x, y, z (m).
        yaw, pitch, roll: the box-to-world rotation R = R_z(yaw) R_y(pitch) R_x(roll) (rad;
            intrinsic z-y'-x'', as for aircraft attitude); pitch and roll default to 0.
    """

    center: np.ndarray
    size: np.ndarray
    yaw: float = 0.0
    pitch: float = 0.0
    roll: float = 0.0

    kind: ClassVar[int] = kernels.BOX
    type_name: ClassVar[str] = "box"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _position(self.center, "center"))
        size = field_vector(self.size, "size", 3)
        if not np.all(size > 0):
            raise ConfigError(f"field 'size' must be positive, got {size.tolist()}")
        object.__setattr__(self, "size", _sizes(size, "size"))
        for name in ("yaw", "pitch", "roll"):
            angle = field_number(getattr(self, name), name)
            if not abs(angle) <= MAX_YAW_RAD:
                raise ConfigError(f"field '{name}' must be within ±{MAX_YAW_RAD:g} rad, got "
                                  f"{angle!r}")
            object.__setattr__(self, name, angle)

    @property
    def rotation(self) -> np.ndarray:
        """float[3, 3] box-to-world rotation R_z(yaw) R_y(pitch) R_x(roll)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        yawed = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
        if self.pitch == 0.0 and self.roll == 0.0:
            return yawed  # exactly, as before boxes could tilt
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        cr, sr = math.cos(self.roll), math.sin(self.roll)
        return yawed @ np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]]) @ \
            np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])

    def packed(self) -> np.ndarray:
        return np.array([*self.center, *(self.size / 2), *self.rotation.T.ravel()])

    def aabb(self) -> tuple[np.ndarray, np.ndarray]:
        extent = np.abs(self.rotation) @ (self.size / 2)
        return self.center - extent, self.center + extent

    def surface_points(self, spacing_m: float) -> np.ndarray:
        spacing_m = _check_spacing(spacing_m)
        axes = [_grid(extent, spacing_m) for extent in self.size]
        faces = []
        for normal_axis in range(3):
            a, b = (i for i in range(3) if i != normal_axis)
            ga, gb = np.meshgrid(axes[a], axes[b], indexing="ij")
            for sign in (-1.0, 1.0):
                face = np.empty((ga.size, 3))
                face[:, a], face[:, b] = ga.ravel(), gb.ravel()
                face[:, normal_axis] = sign * self.size[normal_axis] / 2
                faces.append(face)
        local = np.unique(np.concatenate(faces), axis=0)  # edges are shared by two faces
        return self.center + local @ self.rotation.T

    def to_dict(self) -> dict[str, Any]:
        """Pitch and roll only where set (a yawed box's form is unchanged)."""
        tilt = {k: getattr(self, k) for k in ("pitch", "roll") if getattr(self, k) != 0.0}
        return {"type": "box", "center": self.center.tolist(), "size": self.size.tolist(),
                "yaw": self.yaw, **tilt}


PRIMITIVE_TYPES: dict[str, type[Primitive]] = {"cylinder": Cylinder, "box": Box}


def primitive_from_dict(d: dict[str, Any]) -> Primitive:
    """Build a primitive from its ``to_dict`` form; unknown types or fields raise ValueError."""
    if not isinstance(d, dict):
        raise ConfigError(f"an obstacle must be an object, got {type(d).__name__}")
    kind = d.get("type")
    if kind not in PRIMITIVE_TYPES:
        raise ConfigError(f"field 'type' must be one of {sorted(PRIMITIVE_TYPES)}, got {kind!r}")
    cls = PRIMITIVE_TYPES[kind]
    fields = set(cls.__dataclass_fields__)
    given = set(d) - {"type"}
    if given - fields:
        raise ConfigError(f"unknown field(s) {sorted(given - fields)} for a {kind}")
    required = {"center", "axis", "radius", "height"} if kind == "cylinder" else {"center",
                                                                                  "size"}
    if required - given:
        raise ConfigError(f"missing field(s) {sorted(required - given)} for a {kind}")
    try:
        return cls(**{k: d[k] for k in given})
    except OverflowError:  # an integer too large for a float (e.g. 1e400 written out)
        raise ConfigError(f"a number of this {kind} is too large") from None
