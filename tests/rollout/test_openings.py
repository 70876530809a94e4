"""The opening head's targets: cross-checked against the renderer, written and read back."""

from __future__ import annotations

import numpy as np
import pytest

from pilot.data import DemoStore
from pilot.data.dataset import WindowDataset, mirror
from pilot.rollout.openings import opening_targets, save_opening_targets
from pilot.sensors import DepthCamera
from pilot.world import Arena, Box, make_arena
from pilot.world.arenas import LAYOUTS, WALL_THICKNESS_M


def _sees_through(camera, walls, position, rotation, target) -> bool:
    """Rendered with only the scene's walls, does the pixel at ``target`` see farther than
    the nearest wall ahead, made solid, at that pixel (through its opening)?"""
    h, w = camera.shape
    scene = Arena("quadrotor", "walls", 0, [0, 0, 1.5], [20, 0, 1.5],
                  LAYOUTS["quadrotor"].bounds, walls)
    x = min(float(o.center[0]) for o in walls if o.center[0] > position[0])
    solid = Arena("quadrotor", "solid", 0, [0, 0, 1.5], [20, 0, 1.5],
                  LAYOUTS["quadrotor"].bounds, [Box((x, 0.0, 1.5), (WALL_THICKNESS_M, 400, 400))])
    u, v = np.rint((target + 1) * [(w - 1) / 2, (h - 1) / 2]).astype(int)
    seen = camera.render(scene, position, rotation)[v, u]
    plane = camera.render(solid, position, rotation)[v, u]
    return bool(seen > plane + 0.05 or (seen >= camera.max_range_m > plane))


def test_each_target_is_a_pixel_that_sees_through_the_nearest_wall(walls_store):
    """The renderer, an independent computation, agrees with every sampled target; the
    targets of other steps (a control) do not all pass the same check."""
    store = DemoStore(walls_store)
    targets = opening_targets(store)
    assert targets.shape == (store.committed.steps, 2) and targets.dtype == np.float32
    shown = np.flatnonzero(np.isfinite(targets[:, 0]))
    assert len(shown) > 20 and np.all(np.abs(targets[shown]) <= 1)
    camera = DepthCamera()
    position, rotation = store.read("position_w"), store.read("rotation_wb")
    episode = np.searchsorted(store.episode_ends(), np.arange(len(targets)), side="right")
    seeds = store.read("episode_seed")
    sampled = shown[:: max(1, len(shown) // 30)]
    others = np.random.default_rng(0).permutation(sampled)
    control = []
    for t, other in zip(sampled, others, strict=True):
        scene = make_arena("quadrotor", "varied-walls", int(seeds[episode[t]]))
        walls = [o for o in scene.obstacles
                 if isinstance(o, Box) and o.size[0] == WALL_THICKNESS_M]
        assert _sees_through(camera, walls, position[t], rotation[t], targets[t]), t
        control.append(_sees_through(camera, walls, position[t], rotation[t],
                                     -targets[other]))
    assert not all(control)


def test_targets_round_trip_and_reach_the_windows_mirrored(walls_store, tmp_path):
    targets = save_opening_targets(str(walls_store), str(tmp_path / "o.npy"))
    windows = WindowDataset(walls_store, history=4, window=5,
                            openings=[str(tmp_path / "o.npy")])
    sample = windows[3]
    first = int(windows.firsts[3])
    frames = np.concatenate([windows.history_steps(first)[:-1], np.arange(first, first + 5)])
    np.testing.assert_array_equal(sample["opening_uv"].numpy(), targets[frames])
    flipped = mirror(sample)["opening_uv"].numpy()
    np.testing.assert_array_equal(flipped[:, 0], -targets[frames, 0])
    np.testing.assert_array_equal(flipped[:, 1], targets[frames, 1])


@pytest.mark.parametrize("content, message", [
    (None, "cannot read opening targets"),
    (np.zeros((3, 2), np.float32), r"must be float32\[\d+, 2\]"),
    ("float64", r"must be float32\[\d+, 2\]"),
])
def test_a_bad_targets_file_is_one_line_naming_it(walls_store, tmp_path, content, message):
    path = tmp_path / "bad.npy"
    steps = DemoStore(walls_store).committed.steps
    if content is None:
        path.write_bytes(b"not an array")
    elif isinstance(content, str):
        np.save(path, np.zeros((steps, 2), content))
    else:
        np.save(path, content)
    with pytest.raises(ValueError, match=message) as excinfo:
        WindowDataset(walls_store, history=4, window=5, openings=[str(path)])
    assert "\n" not in str(excinfo.value) and "bad.npy" in str(excinfo.value)
    with pytest.raises(ValueError, match="2 opening-target files for 1 stores"):
        WindowDataset(walls_store, history=4, window=5, openings=[str(path)] * 2)


def test_a_store_of_a_saved_arena_file_has_no_targets(walls_store, tmp_path):
    import json
    import shutil

    copy = tmp_path / "copy.zarr"
    shutil.copytree(walls_store, copy)
    meta = json.loads((copy / "zarr.json").read_text())
    meta["attributes"]["config"]["arena"] = "my_scene.json"
    (copy / "zarr.json").write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="need a named arena"):
        opening_targets(DemoStore(copy))
