import json
import math

import numpy as np
import pytest

from pilot.world import Arena, Box, Cylinder, arena_names, kernels, make_arena
from pilot.world.arenas import ARENAS, GAP_SIDE_M, LAYOUTS, WALL_THICKNESS_M
from pilot.world.realworld import FAMILIES as REAL_WORLD

ALL = [(p, n) for p in ARENAS for n in ARENAS[p]]
#: the arenas whose start and goal the layout fixes (the real-world scenes set their own:
#: tests/world/test_realworld.py)
FIXED_ENDS = [(p, n) for p, n in ALL if ARENAS[p][n].draw != "varied"
              and n not in ("grammar", *REAL_WORLD)]


@pytest.mark.parametrize(("platform", "name"), ALL)
def test_arena_is_a_pure_function_of_its_seed(platform, name):
    a, b = make_arena(platform, name, 3), make_arena(platform, name, 3)
    assert a.to_dict() == b.to_dict()
    assert make_arena(platform, name, 4).to_dict() != a.to_dict()


@pytest.mark.parametrize(("platform", "name"), FIXED_ENDS)
def test_start_goal_and_keep_out(platform, name):
    lay = LAYOUTS[platform]
    for seed in range(5):
        arena = make_arena(platform, name, seed)
        approach = ARENAS[platform][name].approach
        if approach is None:
            assert arena.start[0] == lay.start_x
        else:  # a late approach: nearer the goal, heading up to yaw_max off its bearing
            x_lo, x_hi, yaw_max = approach
            assert x_lo <= arena.start[0] <= x_hi
            bearing = math.atan2(*(arena.goal - arena.start)[1::-1])
            assert abs(arena.start_heading - bearing) <= yaw_max
        assert arena.goal[0] == lay.goal_x
        assert abs(arena.start[1]) <= lay.endpoint_y and abs(arena.goal[1]) <= lay.endpoint_y
        assert arena.start[2] == arena.goal[2] == lay.altitude
        assert np.all(arena.sdf(np.stack([arena.start, arena.goal])) >= lay.keep_out)
        assert arena.bounds.contains(np.stack([arena.start, arena.goal])).all()


@pytest.mark.parametrize(
    ("platform", "name", "density"),
    [("quadrotor", "sparse", 1 / 9), ("quadrotor", "moderate", 1 / 7),
     ("quadrotor", "dense", 1 / 5), ("quadrotor", "tilted", 1 / 7), ("quadrotor", "cube", 1 / 7),
     ("fixedwing", "sparse", 1 / 600), ("fixedwing", "moderate", 1 / 400),
     ("fixedwing", "dense", 1 / 250), ("fixedwing", "sparse-hard", 1 / 250),
     ("fixedwing", "moderate-hard", 1 / 125), ("fixedwing", "dense-hard", 1 / 50)],
)
def test_obstacle_count_is_density_times_area(platform, name, density):
    lay = LAYOUTS[platform]
    arena = make_arena(platform, name, 0)
    assert len(arena.obstacles) == round(density * lay.region_area)
    for o in arena.obstacles:
        assert lay.region_x[0] <= o.center[0] <= lay.region_x[1]
        assert lay.region_y[0] <= o.center[1] <= lay.region_y[1]


def test_train_density_spans_moderate_to_dense_and_differs_from_evaluation():
    counts = {len(make_arena("quadrotor", "train", s).obstacles) for s in range(30)}
    assert min(counts) >= 24 and max(counts) <= 34 and len(counts) > 3
    for name in ("moderate", "dense"):
        assert make_arena("quadrotor", "train", 0).to_dict()["obstacles"] != \
            make_arena("quadrotor", name, 0).to_dict()["obstacles"]


def test_cylinders_radii_and_full_height():
    for platform in ARENAS:
        lay = LAYOUTS[platform]
        for o in make_arena(platform, "dense", 1).obstacles:
            assert isinstance(o, Cylinder)
            assert lay.radius[0] <= o.radius <= lay.radius[1]
            lo, hi = o.aabb()
            assert lo[2] == pytest.approx(0.0) and hi[2] == pytest.approx(lay.obstacle_top)
            np.testing.assert_allclose(o.axis, [0, 0, 1])


def test_tilted_cylinders_tilt_up_to_30_degrees_and_span_the_height():
    tilts = []
    for seed in range(5):
        for o in make_arena("quadrotor", "tilted", seed).obstacles:
            tilt = math.degrees(math.acos(o.axis[2]))
            tilts.append(tilt)
            # the axis segment runs from the ground to the top
            top = o.center + o.axis * o.height / 2
            assert top[2] == pytest.approx(LAYOUTS["quadrotor"].obstacle_top)
    assert 0 <= min(tilts) and max(tilts) <= 30.0 and max(tilts) > 25.0


def test_cubes_sides_and_heights():
    band = LAYOUTS["quadrotor"].bounds.z
    for o in make_arena("quadrotor", "cube", 2).obstacles:
        assert isinstance(o, Box)
        assert np.all(o.size == o.size[0]) and 0.6 <= o.size[0] <= 1.2
        assert band[0] <= o.center[2] <= band[1]


@pytest.mark.parametrize("seed", range(6))
def test_narrow_gap_walls_block_all_but_the_opening(seed):
    arena = make_arena("quadrotor", "narrow_gap", seed)
    lay = LAYOUTS["quadrotor"]
    assert len(arena.obstacles) in (8, 12)  # 2 or 3 walls of 4 boxes
    walls = sorted({round(float(o.center[0]), 9) for o in arena.obstacles})
    assert len(walls) * 4 == len(arena.obstacles)
    ys = np.linspace(*lay.bounds.y, 161)
    zs = np.linspace(*lay.bounds.z, 26)
    grid_y, grid_z = np.meshgrid(ys, zs)
    for x in walls:
        plane = np.column_stack([np.full(grid_y.size, x), grid_y.ravel(), grid_z.ravel()])
        free = arena.sdf(plane) > 0
        # the free part of the wall plane is one square of side 1.3 m
        fy, fz = plane[free, 1], plane[free, 2]
        assert free.any()
        assert np.ptp(fy) <= GAP_SIDE_M and np.ptp(fz) <= GAP_SIDE_M
        assert np.ptp(fy) >= GAP_SIDE_M - 0.11 and np.ptp(fz) >= GAP_SIDE_M - 0.11
        # a ray through the centre of the opening passes the wall
        centre = np.array([x - 1.0, fy.mean(), fz.mean()])
        assert math.isinf(arena.raycast(centre[None], np.array([[1.0, 0, 0]]), 2.0)[0])


def test_round_trip_through_json(tmp_path):
    for platform, name in [("quadrotor", "tilted"), ("quadrotor", "narrow_gap"),
                           ("quadrotor", "varied"),
                           ("quadrotor", "cube"), ("fixedwing", "dense")]:
        arena = make_arena(platform, name, 7)
        path = arena.save(tmp_path / f"{name}.json")
        again = Arena.load(path)
        assert again.to_dict() == arena.to_dict()
        points = np.random.default_rng(0).uniform(arena.bounds.lo, arena.bounds.hi, (50, 3))
        np.testing.assert_array_equal(again.sdf(points), arena.sdf(points))
        assert json.loads(path.read_text())["obstacles"][0]["type"] in ("cylinder", "box")


def test_hand_written_arena_without_version():
    d = {"platform": "quadrotor", "name": "mine", "seed": 0, "start": [0, 0, 1.5],
         "goal": [10, 0, 1.5], "bounds": {"x": [-1, 11], "y": [-3, 3], "z": [0.5, 3]},
         "obstacles": [{"type": "cylinder", "center": [5, 0, 2], "axis": [0, 0, 1],
                        "radius": 0.3, "height": 4},
                       {"type": "box", "center": [7, 1, 1.5], "size": [1, 1, 1]}]}
    arena = Arena.from_dict(d)
    assert arena.sdf(np.array([[5.0, 0.5, 1.5]]))[0] == pytest.approx(0.2)


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda d: d.pop("goal"), r"missing field\(s\) \['goal'\]"),
        (lambda d: d.update(start=[0, 1]), "field 'start'"),
        (lambda d: d["obstacles"][2].update(radius="big"), r"obstacles\[2\]: field 'radius'"),
        (lambda d: d["obstacles"][0].update(type="sphere"), r"obstacles\[0\]: field 'type'"),
        (lambda d: d["obstacles"][1].pop("axis"), r"obstacles\[1\]: missing field"),
        (lambda d: d["bounds"].update(x=[5, 1]), "field 'bounds.x'"),
        (lambda d: d.update(platform="boat"), "unknown platform 'boat'"),
        (lambda d: d.update(seed=1.5), "field 'seed'"),
        (lambda d: d.update(colour="red"), "unknown field"),
        (lambda d: d.update(schema_version=9), "schema_version"),
    ],
)
def test_malformed_arena_names_the_field(edit, message):
    d = make_arena("quadrotor", "dense", 0).to_dict()
    edit(d)
    with pytest.raises(ValueError, match=message):
        Arena.from_dict(d)


def test_unreadable_file_is_one_error(tmp_path):
    path = tmp_path / "arena.json"
    path.write_text('{"platform": "quadrotor", "obst')
    with pytest.raises(ValueError, match="not a readable arena JSON"):
        Arena.load(path)


def test_unknown_names_list_the_choices():
    with pytest.raises(ValueError, match="choose one of: quadrotor, fixedwing"):
        make_arena("boat", "dense", 0)
    with pytest.raises(ValueError, match="choose one of: sparse, moderate, dense, sparse-hard, "
                                         "moderate-hard, dense-hard, train"):
        make_arena("fixedwing", "tilted", 0)
    with pytest.raises(ValueError, match="seed"):
        make_arena("quadrotor", "dense", -1)
    assert arena_names("quadrotor") == ("sparse", "moderate", "dense", "tilted", "cube",
                                        "narrow_gap", "train", "varied", "varied-level",
                                        "varied-walls", "grammar", "colonnade", "stairwell",
                                        "room", "undergrowth", "indoor", "wood", "pillars")


def test_varied_level_is_the_varied_family_at_the_evaluation_height():
    """Its own start and goal at 1.5 m, the varied stream's y, heading and obstacle kinds."""
    for seed in range(5):
        level, varied = (make_arena("quadrotor", n, seed) for n in ("varied-level", "varied"))
        assert level.start[2] == level.goal[2] == 1.5
        assert level.start[1] == varied.start[1] and level.start_yaw == varied.start_yaw
        assert ({type(o) for o in level.obstacles} == {type(o) for o in varied.obstacles})


def _wall_stations(arena: Arena) -> set[float]:
    """The x stations of an arena's walls (their pieces are the boxes WALL_THICKNESS_M thick;
    cubes are at least 0.6 m)."""
    return {round(float(o.center[0]), 6) for o in arena.obstacles
            if isinstance(o, Box) and o.size[0] == WALL_THICKNESS_M}


def test_varied_walls_holds_two_or_three_walls_in_every_scene_on_its_own_stream():
    counts = [len(_wall_stations(make_arena("quadrotor", "varied-walls", s))) for s in range(40)]
    assert set(counts) == {2, 3}
    varied = [len(_wall_stations(make_arena("quadrotor", "varied", s))) for s in range(40)]
    assert 0 in varied  # the varied family itself has scenes without walls
    assert (make_arena("quadrotor", "varied-walls", 0).start.tolist()
            != make_arena("quadrotor", "varied", 0).start.tolist())


def test_queries_check_their_inputs_and_agree_across_kernels():
    arena = make_arena("quadrotor", "dense", 0)
    with pytest.raises(ValueError, match="finite"):
        arena.sdf(np.array([[np.inf, 0.0, 1.0]]))
    with pytest.raises(ValueError, match="finite"):
        arena.raycast(np.array([[np.nan, 0, 1.0]]), np.array([[1.0, 0, 0]]))
    points = np.random.default_rng(0).uniform(arena.bounds.lo, arena.bounds.hi, (2000, 3))
    serial = arena.sdf(points)
    np.testing.assert_array_equal(kernels.sdf_parallel(points, *arena.packed[:2]), serial)
    brute = np.min([o.sdf(points) for o in arena.obstacles], axis=0)
    np.testing.assert_array_equal(serial, brute)


def test_empty_arena():
    arena = Arena("quadrotor", "empty", 0, [0, 0, 1], [5, 0, 1],
                  LAYOUTS["quadrotor"].bounds, [])
    assert math.isinf(arena.sdf(np.zeros((1, 3)))[0])
    assert math.isinf(arena.raycast(np.zeros((1, 3)), np.array([[1.0, 0, 0]]))[0])
    assert arena.surface_points(0.1).shape == (0, 3)


#: sha256 (first 16 hex digits) of each evaluation arena's sorted JSON at seed 1000, its
#: floats rounded to 12 significant digits (floating-point results differ in the last bit
#: between CPUs: the Tilted arena's digest changed between the Intel and AMD machines, the
#: exact operation not isolated): the training
#: families may grow, the arenas the tables are measured in may not move
EVALUATION_DIGESTS = {
    "quadrotor/sparse": "e0f2ee0b32228294", "quadrotor/moderate": "fcc6867d23f92a1a",
    "quadrotor/dense": "e12e91d445129dfa", "quadrotor/tilted": "0c9fcb3c1f9d3f5c",
    "quadrotor/cube": "be676e258173c074", "quadrotor/narrow_gap": "92f5cccada7700b4",
    "fixedwing/sparse": "56f6bacb20108006", "fixedwing/moderate": "60d34200b3074607",
    "fixedwing/dense": "bf871eb7c0afc30e",
    # the paper's stated fixed-wing densities under their -hard names, digested under the old name
    # (the only field that changed): the same obstacles, start and goal as before
    "fixedwing/sparse-hard": "87567de3410c92a6", "fixedwing/moderate-hard": "4b8ddcced058c9db",
    "fixedwing/dense-hard": "e9251894b1f56d4d"}


def _rounded(value):
    if isinstance(value, float):
        return float(f"{value:.12g}")
    if isinstance(value, list):
        return [_rounded(v) for v in value]
    if isinstance(value, dict):
        return {k: _rounded(v) for k, v in value.items()}
    return value


def _digest(platform: str, name: str, seed: int) -> str:
    import hashlib

    d = _rounded(make_arena(platform, name, seed).to_dict())
    d["name"] = name.removesuffix("-hard")
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


@pytest.mark.parametrize("key", sorted(EVALUATION_DIGESTS))
def test_evaluation_arenas_stay_exactly_as_they_are(key):
    platform, name = key.split("/")
    assert _digest(platform, name, 1000) == EVALUATION_DIGESTS[key]


def test_calibrated_fixed_wing_arenas_do_not_replay_the_hard_ones():
    for name in ("sparse", "moderate", "dense"):
        new, hard = (make_arena("fixedwing", n, 1000) for n in (name, f"{name}-hard"))
        assert new.to_dict()["start"] != hard.to_dict()["start"]


def _openings(arena, x):
    """The free cells of the wall plane at ``x`` (y, z on a 5 cm grid) grouped by y."""
    lay = LAYOUTS["quadrotor"]
    ys, zs = np.arange(-7.0, 7.0, 0.05), np.arange(*lay.bounds.z, 0.05)
    gy, gz = np.meshgrid(ys, zs)
    plane = np.column_stack([np.full(gy.size, x), gy.ravel(), gz.ravel()])
    free = (arena.sdf(plane) > 0).reshape(gy.shape).any(axis=0)
    edges = np.flatnonzero(np.diff(np.concatenate([[0], free.astype(int), [0]])))
    return [(ys[a], ys[b - 1]) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def test_varied_family_draws_every_kind_and_its_own_endpoints_and_start_state():
    from pilot.world.arenas import VARIED

    kinds, walls, openings, yaws, speeds, ends = set(), [], [], [], [], []
    for seed in range(40):
        arena = make_arena("quadrotor", "varied", seed)
        arena.check_scene()
        x_walls = set()
        for o in arena.obstacles:
            if isinstance(o, Box) and not np.allclose(o.size, o.size[0]):  # a wall's piece
                x_walls.add(round(float(o.center[0]), 6))
            elif isinstance(o, Box):
                kinds.add("cube")
            else:
                kinds.add("vertical" if o.axis[2] == pytest.approx(1.0) else "tilted")
        walls.append(len(x_walls))
        for x in x_walls:
            gaps = _openings(arena, x)
            openings.append(len(gaps))
            for lo, hi in gaps:
                assert 1.0 - 0.06 <= hi - lo <= 2.0 + 0.06
        heading = math.atan2(*(arena.goal - arena.start)[1::-1])
        yaws.append(math.remainder(arena.start_yaw - heading, 2 * math.pi))
        speeds.append(arena.start_speed)
        ends.append(np.concatenate([arena.start[1:], arena.goal[1:]]))
    assert kinds == {"vertical", "tilted", "cube"}
    assert set(walls) == {0, 1, 2, 3} and set(openings) == {1, 2}
    assert max(np.abs(yaws)) <= VARIED["yaw_offset_rad"] and np.ptp(yaws) > 1.0
    assert 0.0 <= min(speeds) and max(speeds) <= 2.0 and np.ptp(speeds) > 1.5
    ends = np.array(ends)
    assert np.abs(ends[:, [0, 2]]).max() <= 2.0 and np.ptp(ends[:, [0, 2]]) > 3.0
    assert ends[:, [1, 3]].min() >= 1.0 and ends[:, [1, 3]].max() <= 2.5
    assert np.ptp(ends[:, [1, 3]]) > 1.0


def test_a_varied_start_state_is_flown_and_survives_json(tmp_path):
    from pilot.sim.episode import Episode

    arena = make_arena("quadrotor", "varied", 2)
    again = Arena.load(arena.save(tmp_path / "a.json"))
    assert (again.start_yaw, again.start_speed) == (arena.start_yaw, arena.start_speed)
    episode = Episode(again, 0)
    observation = episode.reset()
    expected = arena.start_speed * np.array([math.cos(arena.start_yaw),
                                             math.sin(arena.start_yaw), 0.0])
    np.testing.assert_allclose(episode.vehicle.state.velocity_w, expected)
    assert observation.velocity_h[0] == pytest.approx(arena.start_speed)


@pytest.mark.parametrize(("field", "value", "message"), [
    ("start_speed", -1.0, "start_speed"), ("start_speed", 11.0, "start_speed"),
    ("start_yaw", 7.0, "start_yaw"), ("start_yaw", "north", "start_yaw")])
def test_bad_start_state_names_its_field(field, value, message):
    d = make_arena("quadrotor", "dense", 0).to_dict()
    d[field] = value
    with pytest.raises(ValueError, match=message):
        Arena.from_dict(d)


def test_the_fixed_wing_refuses_a_start_speed():
    d = make_arena("fixedwing", "dense", 0).to_dict()
    d["start_speed"] = 1.0
    with pytest.raises(ValueError, match="cruise speed"):
        Arena.from_dict(d)


def test_wall_openings_are_the_gaps_the_walls_leave():
    """wall_openings recovers each wall's opening: Narrow Gap's one 1.3 m square per wall
    (2–3 walls), every point of its interior free and the wall solid just beside it; no
    rows for an arena without walls; a varied-walls scene has 1–2 openings a wall."""
    from pilot.world.arenas import wall_openings

    for seed in range(5):
        arena = make_arena("quadrotor", "narrow_gap", seed)
        rows = wall_openings(arena)
        assert 2 <= len(rows) <= 3 and len(set(rows[:, 0])) == len(rows)
        np.testing.assert_allclose(rows[:, 3:], GAP_SIDE_M)
        for x, y, z, width, height in rows:
            inside = [[x, y + dy * width, z + dz * height] for dy in (-0.45, 0, 0.45)
                      for dz in (-0.45, 0, 0.45)]
            assert np.all(arena.sdf(np.array(inside)) > 0)
            beside = [[x, y + 0.6 * width, z], [x, y, z + 0.6 * height]]
            assert np.all(arena.sdf(np.array(beside)) < 0)
    assert wall_openings(make_arena("quadrotor", "dense", 0)).shape == (0, 5)
    per_wall = [np.unique(wall_openings(make_arena("quadrotor", "varied-walls", s))[:, 0],
                          return_counts=True)[1] for s in range(30)]
    assert set(np.concatenate(per_wall)) == {1, 2}
