import math

import numpy as np
import pytest

from pilot.geometry.bezier import PiecewiseBezier
from pilot.vehicles import Quadrotor, QuadrotorConfig, Reference


def reference_at(curve: PiecewiseBezier, t: float, yaw: float = 0.0) -> Reference:
    return Reference(curve.position(t), curve.velocity(t), curve.acceleration(t),
                     curve.position(t + 1.0), yaw)


def smooth_curve() -> PiecewiseBezier:
    """An S-bend with a climb: ~2.5 m/s peak, ~3 m/s² peak, starting at rest at the origin."""
    points = np.array([
        [[0, 0, 0], [0, 0, 0], [0, 0, 0], [1, 0.3, 0.1], [2, 0.8, 0.2], [3, 1.0, 0.3]],
        [[3, 1.0, 0.3], [4, 1.2, 0.4], [5, 1.0, 0.5], [6, 0.0, 0.5], [7, -0.5, 0.5],
         [8, -0.5, 0.5]],
    ], dtype=float)
    return PiecewiseBezier(points, 2.0)


@pytest.mark.parametrize("mode", ["rigid", "point_mass"])
def test_tracks_a_smooth_bezier(mode):
    """Stated error: position within 10 cm at every step (RMS within 5 cm)."""
    curve = smooth_curve()
    quad = Quadrotor(QuadrotorConfig(mode=mode))
    quad.reset(np.zeros(3), 0.0)
    errors = []
    for i in range(int(curve.horizon * quad.rate_hz)):
        t = (i + 1) * quad.dt
        heading = curve.velocity(t)
        yaw = math.atan2(heading[1], heading[0]) if np.linalg.norm(heading) > 0.1 else 0.0
        state = quad.step(reference_at(curve, t - quad.dt, yaw))
        errors.append(np.linalg.norm(state.position_w - curve.position(t)))
    errors = np.array(errors)
    assert errors.max() < 0.10
    assert np.sqrt(np.mean(errors**2)) < 0.05
    end_velocity = curve.velocity(curve.horizon)
    assert np.linalg.norm(quad.state.velocity_w - end_velocity) < 0.2


@pytest.mark.parametrize("mode", ["rigid", "point_mass"])
def test_hovers_without_drift(mode):
    quad = Quadrotor(QuadrotorConfig(mode=mode))
    start = np.array([1.0, 2.0, 1.5])
    quad.reset(start, 0.7)
    hold = Reference(start, np.zeros(3), np.zeros(3), start, 0.7)
    for _ in range(10 * quad.rate_hz):
        state = quad.step(hold)
    assert np.linalg.norm(state.position_w - start) < 1e-6
    assert state.yaw == pytest.approx(0.7, abs=1e-9)
    np.testing.assert_allclose(state.rotation_wb[:, 2], [0, 0, 1], atol=1e-9)


def test_attitude_stays_a_rotation_and_limits_hold():
    quad = Quadrotor()
    quad.reset(np.zeros(3), 0.0)
    far = Reference(np.array([50.0, -30.0, 10.0]), np.zeros(3), np.zeros(3), np.zeros(3), 2.0)
    rates = []
    for _ in range(400):
        state = quad.step(far)
        rates.append(np.abs(quad._rate).max())
        r = state.rotation_wb
        assert np.abs(r.T @ r - np.eye(3)).max() < 1e-9
    assert max(rates) <= quad.config.max_body_rate + 1e-12
    thrust_acc = np.linalg.norm(state.acceleration_w + np.array([0, 0, 9.81]))
    assert thrust_acc <= quad.config.thrust_to_weight * 9.81 + 1e-9


def test_bad_config_is_refused():
    with pytest.raises(ValueError, match="choose one of: rigid, point_mass"):
        QuadrotorConfig(mode="jet")
    with pytest.raises(ValueError, match="thrust_to_weight"):
        QuadrotorConfig(thrust_to_weight=0.9)
