"""NavRL's observation, rays and reward against hand-computed values."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pilot.baselines.navrl import observation as nav


def test_ray_order_and_angles_match_hand_computed_directions():
    dirs = nav.ray_directions_g()
    assert dirs.shape == (144, 3)
    np.testing.assert_allclose(np.linalg.norm(dirs, axis=1), 1.0)
    e10, e20 = math.radians(10), math.radians(20)
    # h outer, elevation inner: ray 0 is straight at the goal 10° down, ray 1 level
    np.testing.assert_allclose(dirs[0], [math.cos(e10), 0, -math.sin(e10)], atol=1e-12)
    np.testing.assert_allclose(dirs[1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(dirs[3], [math.cos(e20), 0, math.sin(e20)], atol=1e-12)
    # h = 9 is 90° counter-clockwise (left, +y in g), level beam
    np.testing.assert_allclose(dirs[9 * 4 + 1], [0, 1, 0], atol=1e-12)
    # h = 18 points back, h = 27 right
    np.testing.assert_allclose(dirs[18 * 4 + 1], [-1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(dirs[27 * 4 + 1], [0, -1, 0], atol=1e-12)


def test_the_goal_frame_round_trips_and_is_level():
    start, goal = np.array([0.0, -1.0, 1.0]), np.array([20.0, 3.0, 2.5])
    r_wg = nav.goal_frame(start, goal)
    np.testing.assert_allclose(r_wg.T @ r_wg, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(r_wg[:, 2], [0, 0, 1])
    heading = (goal - start)[:2] / np.linalg.norm((goal - start)[:2])
    np.testing.assert_allclose(r_wg[:2, 0], heading)
    v_w = np.array([1.0, -2.0, 0.5])
    np.testing.assert_allclose(r_wg @ (r_wg.T @ v_w), v_w)


def test_the_state_vector_holds_direction_distances_and_velocity():
    r_wg = nav.goal_frame(np.zeros(3), np.array([0.0, 10.0, 0.0]))  # x_g = world +y
    state = nav.state_vector(np.array([0.0, 0.0, 1.0]), np.array([0.0, 2.0, 0.0]),
                             np.array([3.0, 4.0, 2.0]), r_wg)
    to_goal = np.array([3.0, 4.0, 1.0])
    unit_g = r_wg.T @ (to_goal / np.linalg.norm(to_goal))
    np.testing.assert_allclose(state, [*unit_g, 5.0, 1.0, 2.0, 0.0, 0.0], atol=1e-12)


def test_lidar_values_and_the_action_map():
    np.testing.assert_allclose(nav.lidar_values(np.array([np.inf, 4.0, 6.0, 1.0, 0.0])),
                               [0, 0, 0, 3, 4])
    r_wg = nav.goal_frame(np.zeros(3), np.array([0.0, 5.0, 0.0]))
    np.testing.assert_allclose(nav.velocity_command([1.0, 0.5, 0.5], r_wg, 3.0), [0, 2, 0],
                               atol=1e-12)
    corner = nav.velocity_command([1.0, 1.0, 1.0], r_wg, 3.0)  # the box corner, √12 m/s
    assert np.linalg.norm(corner) == pytest.approx(3.0)
    np.testing.assert_allclose(nav.velocity_command([2.0, -1.0, 0.5], r_wg, 9.0),
                               [2, 2, 0], atol=1e-12)  # clipped to [0, 1]; y_g = −x_w


def test_the_march_finds_a_wall_and_the_side_walls_not_the_ceiling():
    grid = np.zeros((100, 40, 30), dtype=np.uint8)
    grid[25, :, :] = 1  # occupied slab at x ∈ [2.5, 2.6)
    lo, res = np.zeros(3), 0.1
    origin = np.array([0.05, 2.0, 1.5])
    dirs = np.array([[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [0, 0, 1.0]])
    d = nav.march_rays(grid, lo, res, origin, dirs)
    # first sample inside the slab: 0.05 + 2.5 = 2.55 → i = 25
    # up: through the map's ceiling (z = 3 m) unhit, the training rays' rule
    np.testing.assert_allclose(d, [2.5, 2.0, 0.1, nav.RAY_RANGE_M])
    d = nav.march_rays(np.zeros_like(grid), lo, res, np.array([5.0, 2.0, 1.5]),
                       np.array([[1.0, 0, 0]]))
    assert d[0] == nav.RAY_RANGE_M  # no hit within 3.9 m


def test_box_distances_to_the_side_walls():
    dirs = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0],
                     [math.sqrt(0.5), math.sqrt(0.5), 0]])
    d = nav.box_distances(np.array([1.0, 1.0, 1.0]), dirs, np.array([0.0, -2.0]),
                          np.array([3.0, 2.0]))
    np.testing.assert_allclose(d, [2.0, 3.0, np.inf, math.sqrt(2)])


def test_the_front_gate():
    lidar = np.zeros(144)
    assert not nav.front_gate(lidar)
    lidar[0] = 3.0  # the −10° beam straight ahead does not count
    assert not nav.front_gate(lidar)
    lidar[35 * 4 + 2] = 0.2  # 10° right of the goal direction, +10° beam
    assert nav.front_gate(lidar)
    rear = np.zeros(144)
    rear[18 * 4 + 1] = 4.0
    assert not nav.front_gate(rear)


def test_reward_terms_on_a_scripted_step():
    goal = np.array([10.0, 0.0, 1.5])
    d = np.full(144, 4.0)
    d[:72] = 1.0
    terms = nav.reward_terms(np.array([0.0, 0.0, 3.0]), np.array([2.0, 0.0, 0.0]),
                             np.array([1.0, 0.0, 0.0]), goal, d, (1.5, 1.5), 0.016)
    unit = (goal - [0, 0, 3.0]) / np.linalg.norm(goal - [0, 0, 3.0])
    assert terms["velocity"] == pytest.approx(2.0 * unit[0])
    assert terms["alive"] == 1.0
    assert terms["rays"] == pytest.approx(0.5 * math.log(4.0))
    assert terms["dynamic"] == pytest.approx(math.log(4.0))
    assert terms["smoothness"] == pytest.approx(-0.016)
    assert terms["height"] == pytest.approx(-8.0 * (3.0 - 1.7) ** 2)
    assert nav.height_penalty(1.0, 1.5, 2.0) == pytest.approx(0.09)
    assert nav.height_penalty(1.4, 1.5, 2.0) == 0.0
