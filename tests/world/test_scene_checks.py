"""A loaded scene is checked at the boundary (pilot.world.arena's docstring): every number
finite, sizes sane, bounds a proper box, start and goal inside it and clear of every
obstacle, a bounded size; each bad file is one ConfigError naming the file and the field,
and through ``pilot evaluate --arena FILE.json`` one stderr line, exit 2, nothing written."""

from __future__ import annotations

import hashlib
import json
import math
import re
import time

import numpy as np
import pytest

from pilot.cli import main
from pilot.errors import ConfigError
from pilot.world import Arena, Cylinder, make_arena
from pilot.world import arena as rules
from pilot.world.arenas import ARENAS
from pilot.world.primitives import MAX_SIZE_M, Box


def scene() -> dict:
    """A small valid quadrotor scene: obstacles[0] a pole, [1] a box, [2] a tilted pole."""
    return {"schema_version": 1, "platform": "quadrotor", "name": "mine", "seed": 0,
            "start": [0.0, 0.0, 1.5], "goal": [10.0, 0.0, 1.5],
            "bounds": {"x": [-1.0, 11.0], "y": [-3.0, 3.0], "z": [0.5, 3.0]},
            "obstacles": [{"type": "cylinder", "center": [5.0, 0.0, 2.0], "axis": [0, 0, 1],
                           "radius": 0.3, "height": 4.0},
                          {"type": "box", "center": [7.0, 1.0, 1.5], "size": [1, 1, 1],
                           "yaw": 0.3},
                          {"type": "cylinder", "center": [3.0, -1.5, 2.0],
                           "axis": [0.3, 0.0, 1.0], "radius": 0.2, "height": 4.0}]}


def write(tmp_path, d, name="scene.json"):
    path = tmp_path / name
    path.write_text(json.dumps(d))
    return path


def refused(path, match):
    """Arena.load raises one ConfigError line that names the file and matches ``match``."""
    with pytest.raises(ConfigError, match=match) as info:
        Arena.load(path)
    message = str(info.value)
    assert message.startswith(f"{path}: ") and "\n" not in message, message
    return message


def test_the_valid_scene_loads(tmp_path):
    arena = Arena.load(write(tmp_path, scene()))
    assert len(arena.obstacles) == 3 and arena.name == "mine"


EDITS = [  # (id, edit of scene(), what the one line says)
    ("missing-start", lambda d: d.pop("start"), r"missing field\(s\) \['start'\]"),
    ("missing-bounds-axis", lambda d: d["bounds"].pop("z"), "field 'bounds'"),
    ("missing-radius", lambda d: d["obstacles"][0].pop("radius"),
     r"obstacles\[0\]: missing field\(s\) \['radius'\]"),
    ("start-string", lambda d: d.update(start="0,0,1.5"), "field 'start'"),
    ("start-4-numbers", lambda d: d.update(start=[0, 0, 1.5, 1]), "field 'start'"),
    ("goal-with-null", lambda d: d.update(goal=[10, None, 1.5]), "field 'goal'"),
    ("radius-string", lambda d: d["obstacles"][0].update(radius="0.3"),
     r"obstacles\[0\]: field 'radius' must be a number"),
    ("radius-bool", lambda d: d["obstacles"][0].update(radius=True),
     r"obstacles\[0\]: field 'radius' must be a number"),
    ("radius-negative", lambda d: d["obstacles"][0].update(radius=-0.3),
     r"obstacles\[0\]: field 'radius' must be a finite positive"),
    ("radius-zero", lambda d: d["obstacles"][2].update(radius=0),
     r"obstacles\[2\]: field 'radius'"),
    ("radius-1e308", lambda d: d["obstacles"][0].update(radius=1e308),
     r"obstacles\[0\]: field 'radius' must be between 0.001 m and 1000 m"),
    ("radius-tiny", lambda d: d["obstacles"][0].update(radius=1e-9),
     r"field 'radius' must be between"),
    ("height-2km", lambda d: d["obstacles"][0].update(height=2000.0),
     r"field 'height' must be between"),
    ("box-zero-size", lambda d: d["obstacles"][1].update(size=[1, 0, 1]),
     r"obstacles\[1\]: field 'size' must be positive"),
    ("box-size-huge", lambda d: d["obstacles"][1].update(size=[1, 1e6, 1]),
     r"obstacles\[1\]: field 'size' must hold sizes between"),
    ("box-size-2", lambda d: d["obstacles"][1].update(size=[1, 1]), r"field 'size'"),
    ("box-yaw-huge", lambda d: d["obstacles"][1].update(yaw=1e20), r"field 'yaw'"),
    ("box-with-radius", lambda d: d["obstacles"][1].update(radius=1.0),
     r"unknown field\(s\) \['radius'\] for a box"),
    ("tilted-zero-axis", lambda d: d["obstacles"][2].update(axis=[0, 0, 0]),
     r"obstacles\[2\]: field 'axis' must be a non-zero vector"),
    ("axis-denormal-zero", lambda d: d["obstacles"][2].update(axis=[0.0, -0.0, 0.0]),
     r"non-zero vector"),
    ("unknown-type", lambda d: d["obstacles"][0].update(type="sphere"),
     r"obstacles\[0\]: field 'type' must be one of \['box', 'cylinder'\]"),
    ("no-type", lambda d: d["obstacles"][1].pop("type"), r"obstacles\[1\]: field 'type'"),
    ("obstacle-number", lambda d: d["obstacles"].append(3), r"an obstacle must be an object"),
    ("obstacles-dict", lambda d: d.update(obstacles={}), "field 'obstacles' must be a list"),
    ("center-far", lambda d: d["obstacles"][0].update(center=[1e5, 0, 2]),
     r"field 'center' must lie within ±10000 m"),
    ("bounds-zero-size", lambda d: d["bounds"].update(z=[1.5, 1.5]),
     "field 'bounds.z' must be \\[lo, hi\\] with lo < hi"),
    ("bounds-reversed", lambda d: d["bounds"].update(x=[11, -1]), "field 'bounds.x'"),
    ("bounds-huge", lambda d: d["bounds"].update(x=[-1e9, 1e9]), "field 'bounds.x' must lie"),
    ("bounds-list", lambda d: d.update(bounds=[[-1, 11], [-3, 3], [0.5, 3]]),
     "field 'bounds' must be an object"),
    ("platform-unknown", lambda d: d.update(platform="boat"), "unknown platform 'boat'"),
    ("platform-number", lambda d: d.update(platform=1), "field 'platform' must be a string"),
    ("name-list", lambda d: d.update(name=["a"]), "field 'name' must be a string"),
    ("seed-negative", lambda d: d.update(seed=-1), "field 'seed'"),
    ("seed-string", lambda d: d.update(seed="0"), "field 'seed'"),
    ("seed-bool", lambda d: d.update(seed=True), "field 'seed'"),
    ("seed-huge", lambda d: d.update(seed=2**64), "field 'seed'"),
    ("schema-bool", lambda d: d.update(schema_version=True), "schema_version"),
    ("unknown-top-field", lambda d: d.update(wind=3), r"unknown field\(s\) \['wind'\]"),
    # the scene itself
    ("goal-out-of-bounds", lambda d: d.update(goal=[12.0, 0.0, 1.5]),
     r"field 'goal' \[12.0, 0.0, 1.5\] lies outside the bounds"),
    ("start-below-the-band", lambda d: d.update(start=[0.0, 0.0, 0.2]),
     "field 'start' .* lies outside the bounds"),
    ("start-inside-a-pole", lambda d: d.update(start=[5.0, 0.1, 1.5]),
     r"field 'start' \[5.0, 0.1, 1.5\] lies inside obstacles\[0\]"),
    ("goal-inside-a-box", lambda d: d.update(goal=[7.0, 1.0, 1.5]),
     r"field 'goal' .* lies inside obstacles\[1\]"),
    ("start-grazing-a-pole", lambda d: d.update(start=[5.0, 0.5, 1.5]),
     r"field 'start' .* lies 0.2 m from obstacles\[0\]; it must keep at least 0.25 m"),
    ("goal-at-the-start", lambda d: d.update(goal=[0.2, 0.0, 1.5]),
     "field 'goal' is 0.2 m from the start, within the quadrotor's success radius 0.5 m"),
]


@pytest.mark.parametrize(("edit", "match"), [e[1:] for e in EDITS], ids=[e[0] for e in EDITS])
def test_a_bad_scene_is_one_line_naming_file_and_field(tmp_path, edit, match):
    d = scene()
    edit(d)
    refused(write(tmp_path, d), match)
    with pytest.raises(ConfigError, match=match):  # from_dict says the same, without a path
        Arena.from_dict(d)


@pytest.mark.parametrize(("text", "match"), [
    ('{"start": NaN}', "field 'start' must be finite, got nan"),
    ('{"goal": [10, Infinity, 1.5]}', r"field 'goal\[1\]' must be finite, got inf"),
    ('{"bounds": {"x": [-Infinity, 11], "y": [-3, 3], "z": [0.5, 3]}}',
     r"field 'bounds.x\[0\]' must be finite"),
    ('{"obstacles": [{"type": "cylinder", "center": [5, 0, 2], "axis": [0, 0, 1], '
     '"radius": NaN, "height": 4}]}', r"field 'obstacles\[0\].radius' must be finite"),
    ('{"obstacles": [{"type": "box", "center": [5, 0, 2], "size": [1, 1, 1], '
     '"yaw": -Infinity}]}', r"field 'obstacles\[0\].yaw' must be finite"),
    ('{"obstacles": [{"type": "cylinder", "center": [5, 0, 2], "axis": [0, 0, 1], '
     '"radius": 1' + "0" * 400 + ', "height": 4}]}',
     r"field 'obstacles\[0\].radius' is out of range"),
])
def test_non_finite_and_overflowing_numbers_name_their_field(tmp_path, text, match):
    d = scene()
    d.update(json.loads(text, parse_constant=float))
    path = tmp_path / "scene.json"
    path.write_text(json.dumps(d))  # json writes NaN / Infinity literals, as a hand edit may
    refused(path, match)


def test_a_huge_axis_is_normalised_not_overflowed(tmp_path):
    d = scene()
    d["obstacles"][2]["axis"] = [1e308, 0.0, 1e308]  # its norm overflows a float
    arena = Arena.load(write(tmp_path, d))
    np.testing.assert_allclose(arena.obstacles[2].axis, [math.sqrt(0.5), 0, math.sqrt(0.5)])


@pytest.mark.parametrize(("content", "match"), [
    (b'{"platform": "quadrotor", "obst', "not a readable arena JSON file"),
    (b"\xff\xfe\x00garbage", "not a readable arena JSON file"),
    (b"[" * 100_000 + b"]" * 100_000, "not a readable arena JSON file"),
    (b'{"radius": ' + b"1" * 5000 + b"}", "not a readable arena JSON file"),
    (b"[1, 2, 3]", "an arena must be a JSON object, got list"),
    (b"null", "an arena must be a JSON object, got NoneType"),
    (b"", "not a readable arena JSON file"),
])
def test_unreadable_files_are_one_line(tmp_path, content, match):
    path = tmp_path / "scene.json"
    path.write_bytes(content)
    refused(path, match)


def test_a_key_given_twice_is_refused(tmp_path):
    text = json.dumps(scene()).replace('"radius": 0.3', '"radius": 0.3, "radius": 3.0')
    path = tmp_path / "scene.json"
    path.write_text(text)
    refused(path, "key 'radius' is given twice in one object")
    text = json.dumps(scene()).replace('"seed": 0', '"seed": 0, "seed": 1')
    path.write_text(text)
    refused(path, "key 'seed' is given twice")


def test_a_missing_file_and_a_directory_are_one_line(tmp_path):
    refused(tmp_path / "gone.json", r"not a readable arena JSON file \(No such file")
    (tmp_path / "dir.json").mkdir()
    refused(tmp_path / "dir.json", r"not a readable arena JSON file \(not a regular file\)")


def test_a_device_or_a_fifo_named_json_is_refused_without_reading_it(tmp_path):
    import os

    (tmp_path / "zero.json").symlink_to("/dev/zero")  # endless: read_bytes would not return
    refused(tmp_path / "zero.json", r"not a regular file")
    os.mkfifo(tmp_path / "pipe.json")  # opening it would block
    refused(tmp_path / "pipe.json", r"not a regular file")


def big_scene(count: int) -> Arena:
    """A valid arena with ``count`` tiny poles in the obstacle region."""
    base = make_arena("quadrotor", "dense", 0)
    rng = np.random.default_rng(0)
    poles = [Cylinder((rng.uniform(3, 17), rng.uniform(-6, 6), 2.0), (0, 0, 1), 0.01, 0.1)
             for _ in range(count)]
    return Arena("quadrotor", "big", 0, base.start, base.goal, base.bounds,
                 [*base.obstacles, *poles])


@pytest.mark.slow
def test_an_8_5_mb_scene_is_refused_at_once(tmp_path):
    """45 000 primitives (8.5 MB, as in the issue: 150 s of silence before): one line in well
    under a second (measured 0.17 s), before a primitive is built."""
    path = big_scene(45_000).save(tmp_path / "big.json")
    assert 8e6 < path.stat().st_size < rules.MAX_FILE_BYTES
    start = time.perf_counter()
    refused(path, f"field 'obstacles' holds 45034 primitives; this pilot flies at most "
                  f"{rules.MAX_OBSTACLES}")
    assert time.perf_counter() - start < 5.0


def test_the_largest_allowed_scene_loads(tmp_path):
    path = big_scene(rules.MAX_OBSTACLES - 34).save(tmp_path / "max.json")
    start = time.perf_counter()
    arena = Arena.load(path)
    assert len(arena.obstacles) == rules.MAX_OBSTACLES
    assert time.perf_counter() - start < 10.0  # measured 0.6 s


def test_a_file_over_the_size_limit_is_refused_before_it_is_read(tmp_path):
    path = tmp_path / "padded.json"
    with open(path, "wb") as f:
        f.write(json.dumps(scene()).encode())
        f.truncate(rules.MAX_FILE_BYTES + 1)  # sparse: nothing of it is written out
    limit = rules.MAX_FILE_BYTES
    refused(path, f"{limit + 1} bytes; an arena file holds at most {limit}")
    with pytest.raises(ConfigError, match="bytes; an arena file holds at most"):
        Arena.from_json(b" " * (rules.MAX_FILE_BYTES + 1), "text")


@pytest.mark.parametrize(("platform", "name"), [(p, n) for p in ARENAS for n in ARENAS[p]])
def test_generated_arenas_pass_the_scene_check(tmp_path, platform, name):
    """All six quadrotor evaluation arenas, the training arenas and the three fixed-wing
    ones, over several seeds: they keep 1 m / 5 m from start and goal by construction."""
    need = rules.VEHICLE_RADIUS_M[platform] + rules.CLEARANCE_MARGIN_M
    for seed in (0, 1, 2, 1000, 1099):
        arena = make_arena(platform, name, seed)
        arena.check_scene()
        assert np.all(arena.sdf(np.stack([arena.start, arena.goal])) >= need)
        again = Arena.load(arena.save(tmp_path / f"{seed}.json"))
        assert again.to_dict() == arena.to_dict()


def test_the_checks_constants_are_the_vehicles_and_the_episodes():
    from pilot.sim.episode import GOAL_TOLERANCE_M as EPISODE_TOLERANCE
    from pilot.vehicles import FixedWingConfig, QuadrotorConfig

    assert rules.VEHICLE_RADIUS_M == {"quadrotor": QuadrotorConfig().radius_m,
                                "fixedwing": FixedWingConfig().radius_m}
    assert rules.GOAL_TOLERANCE_M == EPISODE_TOLERANCE
    assert MAX_SIZE_M == 1000.0


def test_the_fixedwing_clearance_is_its_own(tmp_path):
    d = make_arena("fixedwing", "sparse", 0).to_dict()
    d["obstacles"] = [{"type": "cylinder", "center": [0.0, d["start"][1] + 1.05, 15.0],
                       "axis": [0, 0, 1], "radius": 0.5, "height": 30.0}]
    refused(write(tmp_path, d), r"lies 0.55 m from obstacles\[0\]; it must keep at least "
                                r"0.6 m \(the fixedwing's radius 0.5 m")


def test_load_with_digest_hashes_the_bytes_it_parsed(tmp_path):
    path = write(tmp_path, scene())
    arena, digest = Arena.load_with_digest(path)
    assert digest == hashlib.sha256(path.read_bytes()).hexdigest()
    assert arena.to_dict() == Arena.load(path).to_dict()


def test_primitives_refuse_insane_sizes_directly():
    with pytest.raises(ConfigError, match="'radius' must be between"):
        Cylinder((0, 0, 0), (0, 0, 1), 1e308, 1.0)
    with pytest.raises(ConfigError, match="'size' must hold sizes between"):
        Box((0, 0, 0), (1.0, 1.0, 1e4))
    with pytest.raises(ConfigError, match="'center' must lie within"):
        Box((0, 0, 1e300), (1.0, 1.0, 1.0))


# --- the same through the CLI: one stderr line, exit 2, no output directory -------------
CLI_CASES = ["radius-1e308", "start-inside-a-pole", "goal-out-of-bounds", "tilted-zero-axis",
             "unknown-type", "box-zero-size", "missing-start"]


@pytest.mark.parametrize("case", CLI_CASES)
def test_cli_refuses_a_bad_scene_with_one_line(tmp_path, capsys, case):
    edit, match = next(e[1:] for e in EDITS if e[0] == case)
    d = scene()
    edit(d)
    path = write(tmp_path, d)
    out = tmp_path / "out"
    assert main(["evaluate", "--planner", "straight", "--arena", str(path), "--trials", "1",
                 "--no-progress", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"pilot: error: {path}: "), err
    assert re.search(match, err[0]), err
    assert not out.exists()


def test_cli_refuses_a_platform_mismatch_naming_the_file(tmp_path, capsys):
    path = make_arena("fixedwing", "sparse", 0).save(tmp_path / "fw.json")
    out = tmp_path / "out"
    assert main(["evaluate", "--planner", "straight", "--arena", str(path), "--trials", "1",
                 "--no-progress", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"pilot: error: {path}: a fixedwing arena, not quadrotor (pass --platform "
                   f"fixedwing)"]
    assert not out.exists()


@pytest.mark.slow
def test_cli_refuses_the_8_5_mb_scene_at_once(tmp_path, capsys):
    path = big_scene(45_000).save(tmp_path / "big.json")
    start = time.perf_counter()
    assert main(["evaluate", "--planner", "straight", "--arena", str(path), "--trials", "1",
                 "--no-progress", "--out", str(tmp_path / "out")]) == 2
    assert time.perf_counter() - start < 5.0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "45034 primitives" in err[0] and str(path) in err[0]
