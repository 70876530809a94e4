"""Where a wall's opening is in each recorded depth frame: the target of the student's
opening head (lab/opening-head), a removed experiment (README here): ``PolicyConfig.
opening_head`` and ``TrainConfig.opening_targets`` are gone from the package, so these
targets train nothing without the package as it was (README here).

For step t of a store, take the nearest wall ahead of the vehicle (the smallest wall x
above the vehicle's, world) and those of its openings whose centre falls inside the image
within the camera's range (0 < z ≤ range); the frame's opening is the one of them nearest
the image centre. Farther walls, which the nearest one hides, and occlusion by other
obstacles are not considered. The target is the centre's image position, normalised so
that the image spans [−1, 1] in both axes:

    u_n = (u − (w − 1)/2) / ((w − 1)/2),  v_n = (v − (h − 1)/2) / ((h − 1)/2)

(u the column, v the row, px: +u_n is the image's right, the vehicle's −y; +v_n is down).
Steps with no such opening (no wall, a wall farther than the range, its openings outside
the image) are NaN. A left–right mirror of the frame maps u_n to −u_n.

The arenas are rebuilt from the store's arena name and each episode's seed (as the
episodes were flown), the camera from the platform and the store's frame size, and the
pose from the recorded ``position_w`` and ``rotation_wb``: nothing the student is given
at flight time, only a label for training. The file is ``float32[T, 2]``, T the store's
committed steps, one row per step in store order.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pilot.data.store import DemoStore
from pilot.errors import ConfigError
from pilot.sensors.depth import DepthCamera
from pilot.world import arena_names, make_arena
from pilot.world.arenas import wall_openings


def opening_targets(store: DemoStore) -> np.ndarray:
    """float32[T, 2] normalised image position (u_n, v_n) of each step's opening; NaN rows
    where there is none (see the module doc)."""
    config = store.config
    platform, arena_name = config.get("platform"), config.get("arena")
    if platform not in ("quadrotor", "fixedwing") or arena_name not in arena_names(platform):
        raise ConfigError(f"{store.path}: opening targets need a named arena, the store was "
                          f"collected in {arena_name!r} ({platform!r})")
    height, width = store.array("depth_mm").shape[1:]
    camera = DepthCamera.for_platform(platform, height=int(height), width=int(width))
    position, rotation = store.read("position_w"), store.read("rotation_wb")
    half = np.array([(width - 1) / 2, (height - 1) / 2])
    out = np.full((len(position), 2), np.nan, dtype=np.float32)
    start = 0
    for end, seed in zip(store.episode_ends(), store.read("episode_seed"), strict=True):
        openings = wall_openings(make_arena(platform, arena_name, int(seed)))[:, :3]
        for t in range(start, int(end)) if len(openings) else ():
            ahead = openings[:, 0] > position[t, 0]  # walls are planes x = const
            if not ahead.any():
                continue
            wall = openings[openings[:, 0] == openings[ahead, 0].min()]
            uv, z = camera.project(wall, position[t], rotation[t])
            inside = ((z > 0) & (z <= camera.max_range_m) & (uv[:, 0] >= 0)
                      & (uv[:, 0] <= width - 1) & (uv[:, 1] >= 0) & (uv[:, 1] <= height - 1))
            if inside.any():
                centred = (uv[inside] - half) / half
                out[t] = centred[np.argmin(np.abs(centred).sum(1))]
        start = int(end)
    return out


def save_opening_targets(store_path: str, out: str) -> np.ndarray:
    """Compute a store's opening targets and write them to ``out`` (``.npy``, atomically);
    returns them."""
    targets = opening_targets(DemoStore(store_path))
    path = Path(out)
    tmp = path.with_name(path.name + ".tmp.npy")
    np.save(tmp, targets)
    tmp.replace(path)
    return targets
