"""The quadrotor's training grammar (arena ``grammar``): scenes composed from a wide set of
geometric elements rather than from the evaluation arenas' own primitives.

Every seed draws its own composition (:func:`compose`), by the one table :data:`GRAMMAR`:

- **elements**, each in the scene's mix with its probability (``kinds_p``; trunks alone
  when none is drawn), scattered at a density U[``density``] per m² of the obstacle region
  (× ``density_with_structures`` when the scene has structures), each kept 1 m clear of
  start and goal:
  ``trunk`` vertical cylinder, r U[``trunk_radius_m``], ground to 4 m;
  ``leaning`` cylinder tilted U[0, ``lean_max_rad``], r U[``beam_radius_m``];
  ``beam`` horizontal cylinder (branch, pipe), length U[``beam_length_m``], any azimuth,
  at z U[``element_z_m``];
  ``block`` box of edges U[``block_side_m``] each, any yaw, pitch and roll;
  ``plate`` box U[``plate_side_m``]² × U[``plate_thickness_m``], any orientation;
  ``fence`` standing box U[``fence_length_m``] long, 0.1 m thick, U[``fence_height_m``]
  tall, any yaw;
  ``overhang`` level plate U[``plate_side_m``]², U[``plate_thickness_m``] thick, its
  underside at z U[``overhang_z_m``] (a low ceiling);
  ``clutter`` small box or ball-like cylinder of size U[``clutter_size_m``], at z
  U[``element_z_m``] (clutter at every height);
- **structures**, 0–2 of them (``structures_p``), each a kind of ``structure_kinds``:
  ``partial_wall`` a wall U[``partial_wall_m``] long that ends, yawed U[±45°] off
  crossing the path; ``window_wall`` a wall across the region with 1–3 windows or doors
  (doors from the ground up to U[``door_top_m``]); ``corridor`` two parallel walls
  U[``corridor_length_m``] long, U[``corridor_width_m``] apart, along the path; ``gates``
  2–4 frames in sequence (two posts and a lintel, openings U[``gate_side_m``]);
- start and goal y U[±``endpoint_y``] m and z U[``endpoint_z``] m, the start heading the
  goal's bearing ± U[0, ``yaw_offset_rad``] at U[``start_speed_mps``].

The six evaluation arenas and the held-out families (:mod:`pilot.world.heldout`) are not
drawn by it; world frame, metres, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pilot.world.layout import (
    MAX_PLACEMENT_TRIES,
    WALL_THICKNESS_M,
    Layout,
    Scene,
    opening_z,
    scatter,
    station,
    wall,
    xy,
)
from pilot.world.primitives import Box, Cylinder, Primitive

GRAMMAR = {
    "kinds_p": {"trunk": 0.6, "leaning": 0.4, "beam": 0.4, "block": 0.4, "plate": 0.4,
                "fence": 0.3, "overhang": 0.25, "clutter": 0.4},
    "density": (1 / 20, 1 / 6), "density_with_structures": 0.5,
    "trunk_radius_m": (0.05, 0.6), "beam_radius_m": (0.04, 0.3),
    "lean_max_rad": math.radians(45.0), "beam_length_m": (1.0, 6.0),
    "element_z_m": (0.2, 3.6), "block_side_m": (0.2, 2.0), "plate_side_m": (0.5, 3.0),
    "plate_thickness_m": (0.03, 0.15), "fence_length_m": (1.5, 6.0),
    "fence_height_m": (0.8, 4.0), "overhang_z_m": (1.6, 2.9), "clutter_size_m": (0.05, 0.3),
    "structures_p": (0.35, 0.35, 0.3),
    "structure_kinds": ("partial_wall", "window_wall", "corridor", "gates"),
    "partial_wall_m": (2.0, 8.0), "door_top_m": (2.2, 3.2), "window_side_m": (0.9, 1.6),
    "corridor_length_m": (4.0, 10.0), "corridor_width_m": (1.4, 3.0),
    "gate_side_m": (1.0, 2.0),
    "endpoint_y": 3.0, "endpoint_z": (0.8, 2.7), "yaw_offset_rad": math.radians(60.0),
    "start_speed_mps": (0.0, 2.0),
}
G = GRAMMAR


def _u(rng: np.random.Generator, key: str) -> float:
    return float(rng.uniform(*G[key]))


def _angles(rng: np.random.Generator) -> dict[str, float]:
    """A uniform yaw and a pitch and roll U[-π/2, π/2] (every orientation of a box)."""
    return {"yaw": float(rng.uniform(0.0, 2 * math.pi)),
            "pitch": float(rng.uniform(-math.pi / 2, math.pi / 2)),
            "roll": float(rng.uniform(-math.pi / 2, math.pi / 2))}


def trunk(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    return Cylinder((x, y, lay.obstacle_top / 2), (0, 0, 1), _u(rng, "trunk_radius_m"),
                    lay.obstacle_top)


def leaning(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    tilt, azimuth = rng.uniform(0.0, G["lean_max_rad"]), rng.uniform(0.0, 2 * math.pi)
    axis = (math.sin(tilt) * math.cos(azimuth), math.sin(tilt) * math.sin(azimuth),
            math.cos(tilt))
    return Cylinder((x, y, lay.obstacle_top / 2), axis, _u(rng, "beam_radius_m"),
                    lay.obstacle_top / math.cos(tilt))


def beam(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    azimuth = rng.uniform(0.0, math.pi)
    return Cylinder((x, y, _u(rng, "element_z_m")), (math.cos(azimuth), math.sin(azimuth), 0),
                    _u(rng, "beam_radius_m"), _u(rng, "beam_length_m"))


def block(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    size = rng.uniform(*G["block_side_m"], size=3)
    return Box((x, y, _u(rng, "element_z_m")), size, **_angles(rng))


def plate(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    size = (_u(rng, "plate_side_m"), _u(rng, "plate_side_m"), _u(rng, "plate_thickness_m"))
    return Box((x, y, _u(rng, "element_z_m")), size, **_angles(rng))


def fence(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    height = _u(rng, "fence_height_m")
    return Box((x, y, height / 2), (_u(rng, "fence_length_m"), 0.1, height),
               float(rng.uniform(0.0, math.pi)))


def overhang(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    thickness = _u(rng, "plate_thickness_m")
    size = (_u(rng, "plate_side_m"), _u(rng, "plate_side_m"), thickness)
    return Box((x, y, _u(rng, "overhang_z_m") + thickness / 2), size,
               float(rng.uniform(0.0, math.pi)))


def clutter(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    z, size = _u(rng, "element_z_m"), _u(rng, "clutter_size_m")
    if rng.random() < 0.5:
        return Box((x, y, z), rng.uniform(0.5, 1.0, size=3) * size, **_angles(rng))
    return Cylinder((x, y, z), rng.normal(size=3) + 1e-9, size / 2, size)


ELEMENTS = {"trunk": trunk, "leaning": leaning, "beam": beam, "block": block,
            "plate": plate, "fence": fence, "overhang": overhang, "clutter": clutter}


def _partial_wall(rng: np.random.Generator, lay: Layout) -> list[Primitive]:
    x, y = xy(rng, lay)
    return [Box((x, y, lay.obstacle_top / 2),
                (WALL_THICKNESS_M, _u(rng, "partial_wall_m"), lay.obstacle_top),
                float(rng.uniform(-math.pi / 4, math.pi / 4)))]


def _window_wall(rng: np.random.Generator, lay: Layout) -> list[Primitive]:
    """A wall across the region with 1–3 openings at least 0.5 m apart: doors (from the
    ground) or windows (inside the flight band)."""
    x = float(rng.uniform(lay.region_x[0] + 1.0, lay.region_x[1] - 1.0))
    openings: list[tuple[float, float, float, float]] = []
    for _ in range(int(rng.integers(1, 4))):
        width = _u(rng, "window_side_m")
        if rng.random() < 0.5:  # a door
            height = _u(rng, "door_top_m")
            z = height / 2
        else:
            height = _u(rng, "window_side_m")
            z = opening_z(rng, lay, height)
        for _ in range(MAX_PLACEMENT_TRIES):
            oy = float(rng.uniform(-5.0, 5.0))
            if all(abs(oy - y) >= (width + w) / 2 + 0.5 for y, _, w, _ in openings):
                openings.append((oy, z, width, height))
                break
    return wall(x, openings, lay)


def _corridor(rng: np.random.Generator, lay: Layout) -> list[Primitive]:
    x, y = xy(rng, lay)
    length, width = _u(rng, "corridor_length_m"), _u(rng, "corridor_width_m")
    yaw = float(rng.uniform(-math.pi / 8, math.pi / 8))
    side = np.array([-math.sin(yaw), math.cos(yaw), 0.0]) * (width + WALL_THICKNESS_M) / 2
    centre = np.array([x, y, lay.obstacle_top / 2])
    return [Box(centre + sign * side, (length, WALL_THICKNESS_M, lay.obstacle_top), yaw)
            for sign in (-1.0, 1.0)]


def _gates(rng: np.random.Generator, lay: Layout) -> list[Primitive]:
    """2–4 gate frames at evenly spaced x stations (±1 m): two posts and a lintel."""
    count = int(rng.integers(2, 5))
    out: list[Primitive] = []
    post = 0.15
    for k in range(count):
        x = station(rng, lay, k, count)
        width, height = _u(rng, "gate_side_m"), _u(rng, "gate_side_m")
        gy, gz = float(rng.uniform(-3.0, 3.0)), opening_z(rng, lay, height)
        top = gz + height / 2
        for sign in (-1.0, 1.0):
            out.append(Box((x, gy + sign * (width + post) / 2, (top + post) / 2),
                           (post, post, top + post)))
        out.append(Box((x, gy, top + post / 2), (post, width + 2 * post, post)))
    return out


STRUCTURES = {"partial_wall": _partial_wall, "window_wall": _window_wall,
              "corridor": _corridor, "gates": _gates}


@dataclass(frozen=True)
class Composition:
    """What a seed drew: the element kinds in its mix and its structures (for tests and
    the coverage report)."""

    kinds: tuple[str, ...]
    structures: tuple[str, ...]


def composition(rng: np.random.Generator) -> Composition:
    kinds = tuple(k for k, p in G["kinds_p"].items() if rng.random() < p) or ("trunk",)
    count = int(rng.choice(len(G["structures_p"]), p=G["structures_p"]))
    structures = tuple(str(rng.choice(G["structure_kinds"])) for _ in range(count))
    return Composition(kinds, structures)


def _clear(pieces: list[Primitive], ends: np.ndarray, keep_out: float) -> bool:
    return all(np.all(p.sdf(ends) >= keep_out) for p in pieces)


def compose(rng: np.random.Generator, lay: Layout) -> Scene:
    """the training grammar: a mix of 8 element kinds (trunks, leaning and horizontal
    cylinders, blocks and plates of any orientation, fences, overhangs, clutter at every
    height) and 0–2 structures (walls that end, walls with windows and doors, corridors,
    gates in sequence); start and goal varied in y and z, a start heading and speed
    (``pilot.world.grammar.GRAMMAR``, below)"""
    y, z = G["endpoint_y"], G["endpoint_z"]
    start = np.array([lay.start_x, rng.uniform(-y, y), rng.uniform(*z)])
    goal = np.array([lay.goal_x, rng.uniform(-y, y), rng.uniform(*z)])
    drawn = composition(rng)
    ends = np.stack([start, goal])
    obstacles: list[Primitive] = []
    for name in drawn.structures:
        for _ in range(MAX_PLACEMENT_TRIES):
            pieces = STRUCTURES[name](rng, lay)
            if _clear(pieces, ends, lay.keep_out):
                obstacles += pieces
                break
    density = _u(rng, "density") * (G["density_with_structures"] if drawn.structures else 1)
    mix = [ELEMENTS[k] for k in drawn.kinds]
    obstacles += scatter(rng, lay, start, goal, round(density * lay.region_area),
                         lambda r, lay_: mix[int(r.integers(len(mix)))](r, lay_))
    heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
    yaw = heading + rng.uniform(-G["yaw_offset_rad"], G["yaw_offset_rad"])
    return Scene(start, goal, obstacles, yaw, float(rng.uniform(*G["start_speed_mps"])))
