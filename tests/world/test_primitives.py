import math

import numpy as np
import pytest
from scipy.spatial import cKDTree

from pilot.world import Box, Cylinder
from pilot.world.primitives import primitive_from_dict

SHAPES = {
    "vertical_cylinder": Cylinder((1.0, -2.0, 2.0), (0, 0, 1), 0.3, 4.0),
    "tilted_cylinder": Cylinder((0.5, 0.2, 1.0), (0.4, -0.3, 0.8), 0.5, 2.5),
    "cube": Box((0.0, 1.0, 1.5), (0.9, 0.9, 0.9), 0.6),
    "wall": Box((5.0, 0.0, 2.0), (0.2, 6.0, 4.0), 0.0),
    "tilted_plate": Box((0.5, -1.0, 1.5), (2.0, 0.15, 1.2), 0.3, pitch=0.4, roll=-0.7),
    "overhang": Box((-1.0, 0.5, 2.5), (0.4, 3.0, 0.3), -1.1, pitch=0.25, roll=0.1),
}


def random_points(rng, shape, n=400):
    lo, hi = shape.aabb()
    return rng.uniform(lo - 0.8, hi + 0.8, size=(n, 3))


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_cylinder_sdf_known_values():
    c = Cylinder((0, 0, 0), (0, 0, 1), 1.0, 2.0)
    points = [[2, 0, 0], [0, 0, 0], [0, 0, 3], [2, 0, 2], [0.5, 0, 0.9]]
    np.testing.assert_allclose(c.sdf(np.array(points, float)),
                               [1.0, -1.0, 2.0, math.sqrt(2), -0.1], atol=1e-12)


def test_box_sdf_known_values_and_yaw():
    b = Box((0, 0, 0), (2, 4, 6), math.pi / 2)  # yawed 90°: its x side runs along world y
    points = [[0, 0, 0], [3, 0, 0], [0, 2, 0], [0, 0, 4], [3, 2, 3]]
    np.testing.assert_allclose(b.sdf(np.array(points, float)),
                               [-1.0, 1.0, 1.0, 1.0, math.sqrt(1 + 1 + 0)], atol=1e-12)


def test_a_tilted_box_is_its_rotation_applied_and_round_trips():
    b = SHAPES["tilted_plate"]
    r = b.rotation
    np.testing.assert_allclose(r @ r.T, np.eye(3), atol=1e-15)
    assert np.linalg.det(r) == pytest.approx(1.0)
    # a point on its own +x face, 0.5 m out along that face's normal: sdf 0.5
    point = b.center + r @ np.array([b.size[0] / 2 + 0.5, 0.05, -0.2])
    assert b.sdf(point[None])[0] == pytest.approx(0.5, abs=1e-12)
    again = primitive_from_dict(b.to_dict())
    assert (again.pitch, again.roll) == (b.pitch, b.roll)
    np.testing.assert_array_equal(again.packed(), b.packed())
    # a yawed box keeps its JSON form, and equals the tilted form at zero tilt
    assert set(SHAPES["cube"].to_dict()) == {"type", "center", "size", "yaw"}
    np.testing.assert_array_equal(Box((1, 2, 3), (1, 2, 3), 0.6, pitch=0.0).rotation,
                                  Box((1, 2, 3), (1, 2, 3), 0.6).rotation)


def test_aabb_contains_the_surface():
    for shape in SHAPES.values():
        lo, hi = shape.aabb()
        pts = shape.surface_points(0.05)
        assert np.all(pts >= lo - 1e-9) and np.all(pts <= hi + 1e-9)
        np.testing.assert_allclose(pts.min(axis=0), lo, atol=0.06)  # and is tight
        np.testing.assert_allclose(pts.max(axis=0), hi, atol=0.06)


@pytest.mark.parametrize("name", list(SHAPES))
def test_surface_points_lie_on_the_surface_and_cover_it(name):
    shape = SHAPES[name]
    spacing = 0.1
    coarse = shape.surface_points(spacing)
    assert np.max(np.abs(shape.sdf(coarse))) < 1e-9
    fine = shape.surface_points(spacing / 7)  # an independent, denser sampling
    gaps, _ = cKDTree(coarse).query(fine)
    assert gaps.max() <= spacing


@pytest.mark.parametrize("name", list(SHAPES))
def test_sdf_matches_brute_force_distance_to_the_surface(name):
    """|sdf| is the distance to the surface: between the distance to a dense surface sample
    set (an upper bound) minus its spacing and that distance."""
    shape = SHAPES[name]
    spacing = 0.01
    surface = cKDTree(shape.surface_points(spacing))
    points = random_points(np.random.default_rng(0), shape)
    sdf = shape.sdf(points)
    nearest, _ = surface.query(points)
    assert np.all(np.abs(sdf) <= nearest + 1e-9)
    assert np.all(nearest <= np.abs(sdf) + spacing)
    assert (sdf < 0).any() and (sdf > 0).any()


def sphere_trace(shape, origin, direction, max_range, eps=1e-9):
    """First hit by marching the SDF: an independent computation of the ray distance."""
    t = 0.0
    for _ in range(100_000):
        d = shape.sdf(origin + t * direction)[0]
        if d < eps:
            return t
        t += d
        if t > max_range:
            return math.inf
    return None  # grazing ray, did not converge


@pytest.mark.parametrize("name", list(SHAPES))
def test_raycast_equals_sphere_tracing(name):
    shape = SHAPES[name]
    rng = np.random.default_rng(1)
    origins = random_points(rng, shape, 300)
    origins = origins[shape.sdf(origins) > 0.01]
    surface = shape.surface_points(0.1)
    targets = surface[rng.integers(0, len(surface), len(origins))]  # aim at it: many hits
    directions = unit(np.where(rng.random((len(origins), 1)) < 0.8, targets - origins,
                               rng.normal(size=origins.shape)))
    distances = shape.raycast(origins, directions, 20.0)
    hits = 0
    for o, d, t in zip(origins, directions, distances, strict=True):
        traced = sphere_trace(shape, o, d, 20.0)
        if traced is None:
            continue
        if math.isinf(traced) or math.isinf(t):
            assert math.isinf(traced) and math.isinf(t)
        else:
            hits += 1
            assert abs(traced - t) < 1e-6
    assert hits > len(origins) // 2


def test_raycast_from_inside_is_zero_and_range_is_respected():
    c = SHAPES["vertical_cylinder"]
    inside = c.center[None]
    assert c.raycast(inside, np.array([[1.0, 0, 0]]))[0] == 0.0
    origin = c.center[None] - [[3.0, 0, 0]]
    assert c.raycast(origin, np.array([[1.0, 0, 0]]), 10.0)[0] == pytest.approx(2.7)
    assert math.isinf(c.raycast(origin, np.array([[1.0, 0, 0]]), 2.0)[0])
    assert math.isinf(c.raycast(origin, np.array([[-1.0, 0, 0]]), 10.0)[0])


def test_bad_inputs_raise():
    c = SHAPES["cube"]
    with pytest.raises(ValueError, match="finite"):
        c.sdf(np.array([[0.0, np.nan, 0.0]]))
    with pytest.raises(ValueError, match=r"\[N, 3\]"):
        c.sdf(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="unit"):
        c.raycast(np.zeros((1, 3)), np.array([[2.0, 0, 0]]))
    with pytest.raises(ValueError, match="radius"):
        Cylinder((0, 0, 0), (0, 0, 1), -1.0, 1.0)
    with pytest.raises(ValueError, match="axis"):
        Cylinder((0, 0, 0), (0, 0, 0), 1.0, 1.0)
    with pytest.raises(ValueError, match="size"):
        Box((0, 0, 0), (1, 0, 1))
    with pytest.raises(ValueError, match="spacing"):
        c.surface_points(0.0)
