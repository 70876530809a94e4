"""The voxel map's update rules (docs/baselines.md): occupancy latency, clearing,
inflation, out-of-map and unknown space, bad pixels, and agreement with the rendered scene."""

from __future__ import annotations

import numpy as np
import pytest

from pilot.errors import ConfigError
from pilot.mapping import EGO_MAP, CameraModel, MapConfig, VoxelMap
from pilot.sensors.depth import DepthCamera

LO, HI = np.array([-2.0, -8.0, 0.5]), np.array([22.0, 8.0, 3.0])
POSITION, ROTATION = np.array([0.0, 0.0, 1.5]), np.eye(3)
# the camera sits 8 cm ahead of the body: a wall at z-depth 3 m is at world x = 3.08
WALL_POINT = np.array([[3.08, 0.0, 1.5]])
FREE_POINT = np.array([[1.5, 0.0, 1.5]])


def camera() -> CameraModel:
    k = DepthCamera.for_platform("quadrotor").intrinsics
    return CameraModel(k.fx, k.fy, k.cx, k.cy, k.height, k.width)


def wall(depth_m: float = 3.0) -> np.ndarray:
    return np.full((64, 112), depth_m, dtype=np.float32)


@pytest.mark.parametrize(("updates", "frames"), [(2, 3), (1, 6)])
def test_a_wall_becomes_occupied_after_the_upstream_number_of_hits(updates, frames):
    grid = VoxelMap(LO, HI, camera(), EGO_MAP.replace(updates_per_frame=updates))
    for _ in range(frames - 1):
        grid.integrate(wall(), POSITION, ROTATION)
    assert not grid.is_occupied(WALL_POINT)[0]
    grid.integrate(wall(), POSITION, ROTATION)
    assert grid.is_occupied(WALL_POINT)[0] and grid.is_inflated(WALL_POINT)[0]
    assert not grid.is_inflated(FREE_POINT)[0] and grid.is_known(FREE_POINT)[0]


def test_an_occupied_voxel_clears_after_one_frame_of_free_rays():
    grid = VoxelMap(LO, HI, camera())
    for _ in range(6):  # saturate at logit(p_max)
        grid.integrate(wall(), POSITION, ROTATION)
    grid.integrate(np.zeros((64, 112), np.float32), POSITION, ROTATION)  # no returns
    assert not grid.is_occupied(WALL_POINT)[0]


def test_inflation_marks_one_voxel_around_an_occupied_one_and_outside_is_occupied():
    grid = VoxelMap(LO, HI, camera())
    for _ in range(3):
        grid.integrate(wall(), POSITION, ROTATION)
    in_front, two_in_front = WALL_POINT - [0.1, 0, 0], WALL_POINT - [0.2, 0, 0]
    assert grid.is_inflated(in_front)[0] and not grid.is_occupied(in_front)[0]
    assert not grid.is_inflated(two_in_front)[0]
    outside = np.array([[30.0, 0.0, 1.5], [5.0, 0.0, 0.2], [5.0, 9.0, 1.5]])
    assert grid.is_inflated(outside).all() and grid.is_occupied(outside).all()
    unseen = np.array([[15.0, 0.0, 1.5]])  # beyond the max ray: never observed
    assert not grid.is_known(unseen)[0] and not grid.is_inflated(unseen)[0]
    ceiling = np.array([[1.0, 0.0, 2.95]])
    assert grid.is_inflated(ceiling)[0] and not grid.is_occupied(ceiling)[0]


def test_invalid_pixels_are_free_rays_and_close_ones_are_skipped():
    grid = VoxelMap(LO, HI, camera())
    depth = wall()
    depth[:, :56] = np.nan  # non-finite reads as invalid (0): a free-space ray
    depth[:, 56:60] = 0.1   # closer than depth_min: skipped
    for _ in range(3):
        grid.integrate(depth, POSITION, ROTATION)
    assert grid.is_occupied(WALL_POINT + np.array([0, -0.5, 0]))[0]  # the right half (y < 0)
    assert not grid.is_occupied(WALL_POINT + np.array([0, 0.5, 0]))[0]


def test_the_map_forgets_what_leaves_the_local_box():
    grid = VoxelMap(LO, HI, camera())
    for _ in range(3):
        grid.integrate(wall(), POSITION, ROTATION)
    grid.integrate(wall(7.0), POSITION + np.array([12.0, 0, 0]), ROTATION)  # 12 m on: > 5.5 m box
    assert not grid.is_known(WALL_POINT)[0] and not grid.is_inflated(WALL_POINT)[0]


def test_rendered_obstacles_land_in_the_inflated_map():
    from pilot.world.arenas import make_arena

    arena = make_arena("quadrotor", "dense", 1000)
    cam = DepthCamera.for_platform("quadrotor")
    position = np.array([2.0, 0.0, 1.5])
    grid = VoxelMap(arena.bounds.lo, arena.bounds.hi, camera())
    rng = np.random.default_rng(0)
    for _ in range(4):
        grid.integrate(cam.render(arena, position, ROTATION, rng), position, ROTATION)
    depth = cam.render(arena, position, ROTATION)
    points = cam.unproject(depth, position, ROTATION)
    points = points[np.isfinite(points[:, 0])]
    points = points[np.linalg.norm(points - position, axis=1) < 4.0]
    assert len(points) > 100
    assert grid.is_inflated(points).mean() > 0.99
    free = position + np.array([[0.3, 0, 0]])  # the vehicle's own neighbourhood is free
    assert arena.sdf(free)[0] > 0.3 and not grid.is_inflated(free)[0]


def test_bad_configs_and_frames_are_one_clear_error():
    with pytest.raises(ConfigError, match="inflation_voxels"):
        MapConfig(inflation_voxels=(1, -1, 1))
    with pytest.raises(ConfigError, match=r"resolution_m=0\.001 is outside its domain"):
        EGO_MAP.replace(resolution_m="0.001")  # a grid that would not fit in memory
    with pytest.raises(ConfigError, match="p_min < p_miss"):
        MapConfig(p_min=0.4)
    with pytest.raises(ConfigError, match="map has no option 'resolution'"):
        EGO_MAP.replace(resolution=0.2)
    with pytest.raises(ConfigError, match="lo < hi"):
        VoxelMap(HI, LO, camera())
    grid = VoxelMap(LO, HI, camera())
    with pytest.raises(ConfigError, match="shape"):
        grid.integrate(np.zeros((10, 10)), POSITION, ROTATION)
