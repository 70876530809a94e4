import math

import numpy as np
import pytest

from pilot.geometry.frames import look_at, rotation_from_euler
from pilot.sensors import DepthCamera
from pilot.sensors.depth import NATIVE_FX
from pilot.world import Arena, Box, make_arena
from pilot.world.arenas import LAYOUTS


def wall_arena(distance_m: float) -> Arena:
    """A huge wall whose face is the plane x = distance_m."""
    wall = Box((distance_m + 0.5, 0.0, 1.5), (1.0, 200.0, 200.0))
    return Arena("quadrotor", "wall", 0, [0, 0, 1.5], [20, 0, 1.5],
                 LAYOUTS["quadrotor"].bounds, [wall])


def poses(arena: Arena, count: int, seed: int = 0):
    """Random free camera poses, yawed, pitched and rolled a little."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        p = rng.uniform([0, -5, 0.6], [18, 5, 2.9])
        if arena.sdf(p[None])[0] < 0.3:
            continue
        r = rotation_from_euler(*rng.uniform([-0.3, -0.3, -math.pi], [0.3, 0.3, math.pi]))
        out.append((p, r))
    return out


def test_intrinsics_scale_from_the_native_d435i():
    native = DepthCamera(480, 848).intrinsics
    assert (native.fx, native.cx, native.cy) == pytest.approx((424.2, 423.4, 240.0))
    k = DepthCamera().intrinsics
    assert (k.height, k.width) == (64, 112)
    assert k.fx == pytest.approx(424.2 * 112 / 848)
    assert k.fy == pytest.approx(424.2 * 64 / 480)
    # the field of view is kept: about 90° × 59°
    hfov = math.degrees(2 * math.atan((k.width / 2) / k.fx))
    vfov = math.degrees(2 * math.atan((k.height / 2) / k.fy))
    assert hfov == pytest.approx(90.0, abs=1.0) and vfov == pytest.approx(59.0, abs=1.0)


def test_pixels_report_z_depth_not_ray_length():
    camera = DepthCamera(translation_b=(0, 0, 0))
    depth = camera.render(wall_arena(3.0), np.array([0, 0, 1.5]), np.eye(3))
    np.testing.assert_allclose(depth, 3.0, atol=1e-5)  # a plane facing the camera is flat


def test_no_return_reads_max_range_and_unprojects_to_nan():
    camera = DepthCamera(translation_b=(0, 0, 0))
    depth = camera.render(wall_arena(9.0), np.array([0, 0, 1.5]), np.eye(3))
    assert np.all(depth == camera.max_range_m)
    assert np.isnan(camera.unproject(depth, np.array([0, 0, 1.5]), np.eye(3))).all()


def test_closer_than_min_range_reads_zero():
    camera = DepthCamera(translation_b=(0, 0, 0))
    depth = camera.render(wall_arena(0.1), np.array([0, 0, 1.5]), np.eye(3))
    assert np.all(depth == 0.0)


@pytest.mark.parametrize("name", ["dense", "tilted", "cube", "narrow_gap"])
def test_depth_and_sdf_agree(name):
    """Unprojected hits lie on obstacle surfaces and the segment camera → hit is free."""
    arena = make_arena("quadrotor", name, 1)
    camera = DepthCamera()
    checked = 0
    for p, r in poses(arena, 12):
        depth = camera.render(arena, p, r)
        points = camera.unproject(depth, p, r)
        hit = ~np.isnan(points[:, 0])
        if not hit.any():
            continue
        assert np.abs(arena.sdf(points[hit])).max() < 2e-3
        origin, _ = camera.pose(p, r)
        fractions = np.linspace(0.0, 0.97, 25)[:, None, None]
        segment = origin + fractions * (points[hit] - origin)
        assert np.all(arena.sdf(segment.reshape(-1, 3)) > 0)
        checked += hit.sum()
    assert checked > 5000


@pytest.mark.parametrize(("platform", "name"), [("quadrotor", "dense"), ("quadrotor", "tilted"),
                                                ("quadrotor", "cube"), ("fixedwing", "dense")])
def test_render_equals_brute_force_raycast(platform, name):
    """The screen-rectangle culling of the renderer changes no pixel: compare with the
    all-primitive ray caster on the same rays (including poses with obstacles beside and
    behind the camera). The range applies to z-depth, as on a RealSense."""
    arena = make_arena(platform, name, 2)
    camera = DepthCamera.for_platform(platform, height=48, width=80)
    scale = 5.0 if platform == "fixedwing" else 1.0
    rng = np.random.default_rng(3)
    for _ in range(10):
        p = rng.uniform(arena.bounds.lo, arena.bounds.hi)
        if arena.sdf(p[None])[0] < 0.05 * scale:
            continue
        r = rotation_from_euler(*rng.uniform([-0.3, -0.3, -math.pi], [0.3, 0.3, math.pi]))
        depth = camera.render(arena, p, r)
        origin, dirs = camera.pixel_rays(p, r)
        t = arena.raycast(np.repeat(origin[None], len(dirs), 0), dirs, math.inf)
        z = t * camera.z_per_metre.reshape(-1)
        expected = np.where(np.isinf(t) | (z >= camera.max_range_m), camera.max_range_m,
                            np.where(z < camera.min_range_m, 0.0, z)).astype(np.float32)
        np.testing.assert_array_equal(depth.reshape(-1), expected)


def test_noise_is_seeded_and_follows_the_stereo_model():
    arena = wall_arena(3.0)
    camera = DepthCamera(240, 424, translation_b=(0, 0, 0))
    pose = (np.array([0, 0, 1.5]), np.eye(3))
    a = camera.render(arena, *pose, rng=np.random.default_rng(7))
    b = camera.render(arena, *pose, rng=np.random.default_rng(7))
    c = camera.render(arena, *pose, rng=np.random.default_rng(8))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    dropped = a == 0
    assert 0.007 < dropped.mean() < 0.013  # ~1 % dropout
    valid = a[~dropped]
    sigma = 3.0**2 * 0.08 / (NATIVE_FX * 0.05)
    assert abs(valid.mean() - 3.0) < 0.1 * sigma
    assert valid.std() == pytest.approx(sigma, rel=0.05)


def test_camera_looks_along_body_x_from_its_mount():
    camera = DepthCamera()  # mounted 8 cm ahead of the body origin
    arena = wall_arena(3.0)
    depth = camera.render(arena, np.array([0, 0, 1.5]), np.eye(3))
    np.testing.assert_allclose(depth, 3.0 - 0.08, atol=1e-5)
    behind = camera.render(arena, np.array([0, 0, 1.5]), look_at([-1.0, 0, 0]))
    assert np.all(behind == camera.max_range_m)


def test_bad_poses_raise():
    camera = DepthCamera()
    arena = wall_arena(3.0)
    with pytest.raises(ValueError, match="position_w"):
        camera.render(arena, np.array([0, np.nan, 1.5]), np.eye(3))
    with pytest.raises(ValueError, match="rotation_wb"):
        camera.render(arena, np.zeros(3), 2 * np.eye(3))
    with pytest.raises(ValueError, match="depth must have shape"):
        camera.unproject(np.zeros((10, 10)), np.zeros(3), np.eye(3))
    with pytest.raises(ValueError, match="unknown platform"):
        DepthCamera.for_platform("boat")
    assert DepthCamera.for_platform("fixedwing").max_range_m == 30.0


def test_project_is_the_inverse_of_unproject():
    """Each valid pixel's world point (unproject) projects back onto that pixel's centre at
    its depth, from rolled and pitched poses."""
    arena = make_arena("quadrotor", "dense", 3)
    camera = DepthCamera()
    h, w = camera.shape
    rows, cols = np.meshgrid(np.arange(h), np.arange(w), indexing="ij")
    for p, r in poses(arena, 3, seed=7):
        depth = camera.render(arena, p, r)
        points = camera.unproject(depth, p, r)
        valid = np.isfinite(points[:, 0])
        uv, z = camera.project(points[valid], p, r)
        np.testing.assert_allclose(uv[:, 0], cols.reshape(-1)[valid], atol=1e-6)
        np.testing.assert_allclose(uv[:, 1], rows.reshape(-1)[valid], atol=1e-6)
        np.testing.assert_allclose(z, depth.reshape(-1)[valid], atol=1e-5)
    _, z = camera.project([[-5.0, 0.0, 1.5]], [0.0, 0.0, 1.5], np.eye(3))
    assert z[0] < 0  # behind the camera
