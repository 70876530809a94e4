"""The evaluation and training arenas (docs/design.md §5), pure functions of (platform, name,
seed).

Quadrotor: start (0, U[-1, 1], 1.5), goal (20, U[-1, 1], 1.5); obstacles in x ∈ [3, 17],
y ∈ [-6, 6]; bounds x ∈ [-2, 22], y ∈ [-8, 8], z ∈ [0.5, 3.0] (the flight band); obstacles
stand from the ground to 4 m and keep 1.0 m from start and goal.

Fixed-wing: altitude 10 m; start (0, U[-5, 5]), goal (100, U[-5, 5]); obstacles in
x ∈ [10, 90], y ∈ [-30, 30]; bounds x ∈ [-10, 110], y ∈ [-40, 40], z ∈ [5, 15];
cylinders 30 m tall keep 5 m from start and goal (our choice: the turn radius is ~6 m).
Sparse / Moderate / Dense hold 1/600, 1/400, 1/250 cylinders per m² (calibrated to the
paper's TL and D2NO); ``sparse-hard`` / ``moderate-hard`` / ``dense-hard`` are the
paper's stated 1/250, 1/125, 1/50, each on its own stream (``ArenaSpec.stream``).

Obstacle count = round(density × obstacle-region area). Obstacles may overlap (uniform
placement, as a Poisson scene would). Each (platform, name, seed) seeds its own stream, so
the ``train`` arenas never replay an evaluation arena, whatever the seed.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, replace

import numpy as np

from pilot.errors import ConfigError
from pilot.validation import check_choice
from pilot.world import grammar, heldout, realworld
from pilot.world.arena import PLATFORMS, Arena
from pilot.world.layout import (
    LAYOUTS,
    MAX_PLACEMENT_TRIES,
    WALL_THICKNESS_M,
    Draw,
    Layout,
    SceneDraw,
    opening_z,
    scatter,
    station,
    wall,
    xy,
)
from pilot.world.primitives import Box, Cylinder, Primitive

GAP_SIDE_M = 1.3
MAX_TILT_RAD = math.radians(30.0)
CUBE_SIDE_M = (0.6, 1.2)
OPENING_SIDE_M = (1.0, 2.0)
#: The quadrotor's varied training family (arena ``varied``): every seed draws its own
#: composition. Each of vertical cylinders, tilted cylinders and cubes is in the mix with
#: ``kind_probability`` (vertical cylinders alone when none is drawn); 0–3 walls with
#: probabilities ``walls_p``, each with 1–2 openings of U[1, 2] m × U[1, 2] m; the scattered
#: obstacles' density U[``density``] per m², times ``density_with_walls`` when there are
#: walls; start and goal y ~ U[±``endpoint_y``] m and z ~ U[``endpoint_z``] m; start heading
#: the goal's direction ± U[0, ``yaw_offset_rad``]; start speed U[``start_speed_mps``].
VARIED = {"kind_probability": 0.6, "walls_p": (0.45, 0.2, 0.2, 0.15),
          "density": (1 / 12, 1 / 5), "density_with_walls": 0.5, "endpoint_y": 2.0,
          "endpoint_z": (1.0, 2.5), "yaw_offset_rad": math.radians(45.0),
          "start_speed_mps": (0.0, 2.0)}

def vertical_cylinder(rng: np.random.Generator, lay: Layout) -> Primitive:
    x, y = xy(rng, lay)
    return Cylinder((x, y, lay.obstacle_top / 2), (0.0, 0.0, 1.0), rng.uniform(*lay.radius),
                    lay.obstacle_top)


def tilted_cylinder(rng: np.random.Generator, lay: Layout) -> Primitive:
    """A cylinder tilted by U[0°, 30°] toward a uniform azimuth, long enough to span the
    same height as the vertical ones."""
    x, y = xy(rng, lay)
    radius = rng.uniform(*lay.radius)
    tilt, azimuth = rng.uniform(0.0, MAX_TILT_RAD), rng.uniform(0.0, 2 * math.pi)
    axis = np.array([math.sin(tilt) * math.cos(azimuth), math.sin(tilt) * math.sin(azimuth),
                     math.cos(tilt)])
    axis /= np.linalg.norm(axis)  # as every arena of this family was drawn: normalised here
    return Cylinder((x, y, lay.obstacle_top / 2), axis, radius,
                    lay.obstacle_top / math.cos(tilt))


def cube(rng: np.random.Generator, lay: Layout) -> Primitive:
    """A cube of side U[0.6, 1.2] m, yaw U[0, π/2), centre height over the flight band."""
    x, y = xy(rng, lay)
    side = rng.uniform(*CUBE_SIDE_M)
    z = rng.uniform(*lay.bounds.z)
    return Box((x, y, z), (side, side, side), rng.uniform(0.0, math.pi / 2))


def wall_openings(arena: Arena) -> np.ndarray:
    """The openings of an arena's walls (as :func:`_wall` stores them: unyawed boxes
    ``WALL_THICKNESS_M`` thick in x, one below and one above each opening): float[N, 5]
    rows (x, y, z, width, height), the wall's centre plane x and the opening's centre y, z
    and size (m, world), sorted by x then y; zero rows for an arena without walls."""
    pieces: dict[tuple[float, float, float], list[Box]] = {}
    for o in arena.obstacles:
        if isinstance(o, Box) and o.yaw == 0.0 and o.size[0] == WALL_THICKNESS_M:
            key = (round(float(o.center[0]), 6), round(float(o.center[1]), 6),
                   round(float(o.size[1]), 6))
            pieces.setdefault(key, []).append(o)
    rows = []
    for boxes in pieces.values():
        if len(boxes) != 2:  # a full-height piece beside the openings (or not a wall)
            continue
        below, above = sorted(boxes, key=lambda b: float(b.center[2]))
        bottom = float(below.center[2] + below.size[2] / 2)
        top = float(above.center[2] - above.size[2] / 2)
        if float(below.center[2] - below.size[2] / 2) == 0.0 and top > bottom:
            rows.append((float(below.center[0]), float(below.center[1]), (bottom + top) / 2,
                         float(below.size[1]), top - bottom))
    return np.array(sorted(rows), dtype=np.float64).reshape(-1, 5)


def _walls(rng: np.random.Generator, lay: Layout) -> list[Primitive]:
    """2–3 walls across the whole flight region, each with one square 1.3 m opening.

    Walls sit near evenly spaced x stations (±1 m), span y beyond the bounds and z from the
    ground to the obstacle top; the opening centre is y ~ U[-5, 5] m and z within the band
    with 0.15 m to spare. Each wall is stored as four boxes around its opening.
    """
    n_walls = int(rng.integers(2, 4))
    boxes: list[Primitive] = []
    for k in range(n_walls):
        x = station(rng, lay, k, n_walls)
        gy = rng.uniform(-5.0, 5.0)
        gz = opening_z(rng, lay, GAP_SIDE_M)
        boxes += wall(x, [(gy, gz, GAP_SIDE_M, GAP_SIDE_M)], lay)
    return boxes


def _varied_walls(rng: np.random.Generator, lay: Layout, count: int) -> list[Primitive]:
    """``count`` walls at evenly spaced x stations (±1 m), each with 1–2 openings of width
    and height U[1.0, 2.0] m at y ~ U[-5, 5] m (two openings at least 0.5 m apart)."""
    boxes: list[Primitive] = []
    for k in range(count):
        x = station(rng, lay, k, count)
        openings: list[tuple[float, float, float, float]] = []
        for _ in range(int(rng.integers(1, 3))):
            width, height = rng.uniform(*OPENING_SIDE_M, size=2)
            for _ in range(MAX_PLACEMENT_TRIES):
                gy = rng.uniform(-5.0, 5.0)
                if all(abs(gy - oy) >= (width + ow) / 2 + 0.5 for oy, _, ow, _ in openings):
                    openings.append((gy, opening_z(rng, lay, height), width, height))
                    break
        boxes += wall(x, openings, lay)
    return boxes


def _varied(rng: np.random.Generator, lay: Layout, start: np.ndarray, goal: np.ndarray,
            walls_p: tuple[float, ...] = VARIED["walls_p"]) -> list[Primitive]:
    """One composition of the varied training family (see ``VARIED``); ``walls_p``: the
    probabilities of 0, 1, 2, 3 walls."""
    kinds = [draw for draw in (vertical_cylinder, tilted_cylinder, cube)
             if rng.random() < VARIED["kind_probability"]] or [vertical_cylinder]
    n_walls = int(rng.choice(len(walls_p), p=walls_p))
    density = rng.uniform(*VARIED["density"]) * (VARIED["density_with_walls"] if n_walls else 1)
    count = round(density * lay.region_area)
    mixed: Draw = lambda r, lay_: kinds[int(r.integers(len(kinds)))](r, lay_)  # noqa: E731
    return _varied_walls(rng, lay, n_walls) + scatter(rng, lay, start, goal, count, mixed)


@dataclass(frozen=True)
class ArenaSpec:
    """How one named arena fills its obstacle region."""

    draw: Draw | str  # "walls": the Narrow Gap; "varied": the varied training family
    density: tuple[float, float]  # obstacles per m², drawn uniformly when lo < hi
    radius: tuple[float, float] | None = None  # cylinder radii (m); None: the layout's
    stream: str | None = None  # the name that seeds the arena's stream; None: its own
    #: a training family of late approaches: (x_lo, x_hi, yaw_max) puts the start at
    #: x ~ U[x_lo, x_hi] m, heading the goal's bearing ± U[0, yaw_max] rad; None: the layout's
    approach: tuple[float, float, float] | None = None
    #: the varied family's start and goal height range (m); None: ``VARIED["endpoint_z"]``
    endpoint_z: tuple[float, float] | None = None
    #: the varied family's probabilities of 0, 1, 2, 3 walls; None: ``VARIED["walls_p"]``
    walls_p: tuple[float, float, float, float] | None = None
    #: a scene family that draws the whole scene (``draw`` unused): the training grammar
    #: and the held-out families
    scene: SceneDraw | None = None


ARENAS: dict[str, dict[str, ArenaSpec]] = {
    "quadrotor": {
        "sparse": ArenaSpec(vertical_cylinder, (1 / 9, 1 / 9)),
        "moderate": ArenaSpec(vertical_cylinder, (1 / 7, 1 / 7)),
        "dense": ArenaSpec(vertical_cylinder, (1 / 5, 1 / 5)),
        "tilted": ArenaSpec(tilted_cylinder, (1 / 7, 1 / 7)),
        "cube": ArenaSpec(cube, (1 / 7, 1 / 7)),
        "narrow_gap": ArenaSpec("walls", (0.0, 0.0)),
        "train": ArenaSpec(vertical_cylinder, (1 / 7, 1 / 5)),
        "varied": ArenaSpec("varied", (0.0, 0.0)),
        # the varied scenes (their stream) with start and goal at the evaluation arenas'
        # 1.5 m: the goal's relative height then tells the student its altitude
        "varied-level": ArenaSpec("varied", (0.0, 0.0), stream="varied",
                                  endpoint_z=(1.5, 1.5)),
        # the varied family with 2 or 3 walls in every scene (its own stream): DAgger's
        # scenes for a student that stops at walls
        "varied-walls": ArenaSpec("varied", (0.0, 0.0), walls_p=(0.0, 0.0, 0.5, 0.5)),
        # the training grammar: geometry of every kind, not the evaluation arenas'
        "grammar": ArenaSpec("scene", (0.0, 0.0), scene=grammar.compose),
        # held out: never trained on or chosen by (pilot.world.heldout)
        **{name: ArenaSpec("scene", (0.0, 0.0), scene=draw)
           for name, draw in heldout.FAMILIES.items()},
        # after the paper's real-world flights (pilot.world.realworld)
        **{name: ArenaSpec("scene", (0.0, 0.0), scene=draw)
           for name, draw in realworld.FAMILIES.items()},
    },
    # Sparse / Moderate / Dense calibrated so that the expert's TL and D2NO land near the
    # paper's Table VI (benchmarks/calibrate_fixedwing.py, docs/arenas.md); the paper's
    # stated densities, far more obstructed, stay as the -hard ones (their own streams)
    "fixedwing": {
        "sparse": ArenaSpec(vertical_cylinder, (1 / 600, 1 / 600), stream="sparse/calibrated"),
        "moderate": ArenaSpec(vertical_cylinder, (1 / 400, 1 / 400),
                              stream="moderate/calibrated"),
        "dense": ArenaSpec(vertical_cylinder, (1 / 250, 1 / 250), stream="dense/calibrated"),
        "sparse-hard": ArenaSpec(vertical_cylinder, (1 / 250, 1 / 250), stream="sparse"),
        "moderate-hard": ArenaSpec(vertical_cylinder, (1 / 125, 1 / 125), stream="moderate"),
        "dense-hard": ArenaSpec(vertical_cylinder, (1 / 50, 1 / 50), stream="dense"),
        "train": ArenaSpec(vertical_cylinder, (1 / 400, 1 / 250)),
        # the train arenas' obstacles, the aircraft starting 20–70 m before the goal up to
        # 90° off its bearing: final approaches with the goal to the side
        "train-approach": ArenaSpec(vertical_cylinder, (1 / 400, 1 / 250),
                                    approach=(30.0, 80.0, math.radians(90.0))),
    },
}


def arena_names(platform: str) -> tuple[str, ...]:
    """The arena names of a platform."""
    _check_platform(platform)
    return tuple(ARENAS[platform])


def _check_platform(platform: str) -> None:
    check_choice(platform, PLATFORMS, "platform")


def arena_rng(platform: str, name: str, seed: int) -> np.random.Generator:
    """The generator of one arena: its own stream for each (platform, name, seed)."""
    tags = [zlib.crc32(platform.encode()), zlib.crc32(name.encode())]
    return np.random.default_rng(np.random.SeedSequence([seed, *tags]))


def make_arena(platform: str, name: str, seed: int) -> Arena:
    """Build the named arena of a platform: a pure function of its arguments.

    Raises:
        ValueError: unknown platform or name (the message lists the valid ones), or a seed
            that is not a non-negative integer.
    """
    _check_platform(platform)
    check_choice(name, ARENAS[platform], f"{platform} arena")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed must be a non-negative integer, got {seed!r}")
    return build_arena(platform, name, int(seed), ARENAS[platform][name])


def build_arena(platform: str, name: str, seed: int, spec: ArenaSpec) -> Arena:
    """The arena ``spec`` draws at ``seed`` (``make_arena`` without the registry: what a
    calibration tries before it is named)."""
    lay = LAYOUTS[platform]
    if spec.radius is not None:
        lay = replace(lay, radius=spec.radius)
    rng = arena_rng(platform, spec.stream or name, seed)
    if spec.scene is not None:
        scene = spec.scene(rng, lay)
        return Arena(platform, name, int(seed), scene.start, scene.goal, lay.bounds,
                     scene.obstacles, start_yaw=scene.start_yaw, start_speed=scene.start_speed)
    if spec.draw == "varied":
        y, z = VARIED["endpoint_y"], spec.endpoint_z or VARIED["endpoint_z"]
        start = np.array([lay.start_x, rng.uniform(-y, y), rng.uniform(*z)])
        goal = np.array([lay.goal_x, rng.uniform(-y, y), rng.uniform(*z)])
        obstacles = _varied(rng, lay, start, goal, spec.walls_p or VARIED["walls_p"])
        heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
        yaw = heading + rng.uniform(-VARIED["yaw_offset_rad"], VARIED["yaw_offset_rad"])
        return Arena(platform, name, int(seed), start, goal, lay.bounds, obstacles,
                     start_yaw=yaw, start_speed=rng.uniform(*VARIED["start_speed_mps"]))
    start = np.array([lay.start_x, rng.uniform(-lay.endpoint_y, lay.endpoint_y), lay.altitude])
    goal = np.array([lay.goal_x, rng.uniform(-lay.endpoint_y, lay.endpoint_y), lay.altitude])
    yaw = None
    if spec.approach is not None:
        x_lo, x_hi, yaw_max = spec.approach
        start[0] = rng.uniform(x_lo, x_hi)
        yaw = math.atan2(goal[1] - start[1], goal[0] - start[0]) + rng.uniform(-yaw_max,
                                                                                yaw_max)
    if spec.draw == "walls":
        obstacles = _walls(rng, lay)
    else:
        density = rng.uniform(*spec.density)
        count = round(density * lay.region_area)
        obstacles = scatter(rng, lay, start, goal, count, spec.draw)
    return Arena(platform, name, int(seed), start, goal, lay.bounds, obstacles, start_yaw=yaw)
