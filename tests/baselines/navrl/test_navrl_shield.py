"""The safety shield's cases: no threat leaves the velocity alone, a head-on obstacle
deflects it out of the velocity obstacle, the height planes, and the clustering."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pilot.baselines.navrl.shield import (
    ShieldConfig,
    clusters,
    obstacle_spheres,
    shield,
    vo_plane,
)
from pilot.errors import ConfigError

CONFIG = ShieldConfig()
HERE = np.array([0.0, 0.0, 1.5])


def wall_hits(x: float, half_width: float = 0.3) -> np.ndarray:
    """Hit points on a short wall facing the drone at distance x (m)."""
    ys = np.linspace(-half_width, half_width, 7)
    return np.stack([np.full_like(ys, x), ys, np.full_like(ys, 1.5)], -1)


def test_dbscan_separates_groups_and_drops_noise():
    a = wall_hits(2.0)
    b = wall_hits(2.0) + np.array([0, 3.0, 0])
    noise = np.array([[0.0, -3.0, 1.5]])
    found = clusters(np.concatenate([a, b, noise]), CONFIG.cluster_radius_m, 2)
    assert [list(c) for c in found] == [list(range(7)), list(range(7, 14))]
    assert clusters(np.zeros((0, 3)), 0.4, 2) == []


def test_border_points_join_their_core_neighbour():
    line = np.array([[0.3 * i, 0.0, 0.0] for i in range(5)] + [[5.0, 0.0, 0.0]])
    # min_points 3: the ends have one neighbour (border), the middle three are core
    (members,) = clusters(line, 0.35, 3)
    np.testing.assert_array_equal(members, [0, 1, 2, 3, 4])


def test_a_cluster_becomes_a_sphere_behind_its_face():
    (centre, radius), = obstacle_spheres(wall_hits(2.0), HERE, CONFIG)
    assert radius == pytest.approx(1.5 * 0.3)
    np.testing.assert_allclose(centre, [2.3, 0.0, 1.5])  # pushed 0.3 m away from the drone


def test_no_threat_leaves_the_velocity_alone():
    v = np.array([0.0, 2.0, 0.0])  # flying sideways, past the wall
    result = shield(v, HERE, wall_hits(2.0), 2.0, CONFIG)
    assert not result.active and result.obstacles == 1
    np.testing.assert_array_equal(result.velocity_w, v)
    assert not shield(v, HERE, np.zeros((0, 3)), 2.0, CONFIG).active


def test_a_head_on_obstacle_deflects_the_velocity_out_of_its_velocity_obstacle():
    v = np.array([2.0, 0.0, 0.0])
    hits = wall_hits(2.0)
    result = shield(v, HERE, hits, 2.0, CONFIG)
    assert result.active and not result.failed
    (centre, radius), = obstacle_spheres(hits, HERE, CONFIG)
    n, point, in_vo = vo_plane(centre - HERE, v, radius, CONFIG)
    assert in_vo
    safe = result.velocity_w
    assert n @ (safe - point) >= -1e-4  # on the safe side of the plane
    # outside the cone (up to the solver's tolerance): the angle to the centre ≥ its half-angle
    p = centre - HERE
    angle = math.acos(p @ safe / (np.linalg.norm(p) * np.linalg.norm(safe)))
    assert angle >= math.asin(radius / np.linalg.norm(p)) - 1e-3
    assert safe[1] > 0  # head-on, it turns left
    assert np.all(np.abs(safe) <= 2.0 + 1e-6)
    # the smallest change: the part along the plane's normal only
    assert np.linalg.norm(safe - v) < np.linalg.norm(v)


def test_inside_an_obstacle_the_plane_points_out():
    n, _, in_vo = vo_plane(np.array([0.2, 0.0, 0.0]), np.array([1.0, 0.0, 0.0]), 0.5, CONFIG)
    assert in_vo and n[0] < 0


def test_the_height_planes():
    low = np.array([0.0, 0.0, 0.8])
    result = shield(np.array([1.0, 0.0, -0.5]), low, np.zeros((0, 3)), 2.0, CONFIG)
    assert result.active
    assert result.velocity_w[2] == pytest.approx(0.0, abs=1e-5)
    np.testing.assert_allclose(result.velocity_w[:2], [1.0, 0.0], atol=1e-5)
    high = shield(np.array([0.0, 0.0, 0.5]), np.array([0.0, 0.0, 2.5]), np.zeros((0, 3)),
                  2.0, CONFIG)
    assert high.velocity_w[2] == pytest.approx(0.0, abs=1e-5)


def test_a_bad_config_is_refused():
    with pytest.raises(ConfigError):
        ShieldConfig(time_horizon_s=0.0)
    with pytest.raises(ConfigError, match="low < high"):
        ShieldConfig(z_band_m=(2.0, 1.0))
    with pytest.raises(ConfigError, match=r"z_band_m=.* is outside its domain"):
        ShieldConfig(z_band_m=(0.7, float("nan")))
    assert math.isclose(CONFIG.cluster_radius_m ** 2, 0.2)
