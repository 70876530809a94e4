import math

import numpy as np
import pytest

from pilot.vehicles import FixedWing, FixedWingConfig, Reference
from pilot.vehicles.fixedwing import l1_lateral_acceleration


def fly(plane: FixedWing, reference_fn, seconds: float):
    track = []
    for _ in range(int(seconds * plane.rate_hz)):
        state = plane.step(reference_fn(state_of(plane)))
        track.append(state)
    return track


def state_of(plane):
    return plane.state


def test_l1_converges_onto_a_straight_line():
    plane = FixedWing()
    plane.reset(np.array([0.0, 15.0, 10.0]), 0.4)  # 15 m off the line, heading away from it

    def on_line(state):
        ahead = np.array([state.position_w[0] + 10.0, 0.0, 10.0])  # 1 s ahead at 10 m/s
        return Reference(ahead, np.array([10.0, 0, 0]), np.zeros(3), ahead, 0.0)

    track = fly(plane, on_line, 30.0)
    ys = np.array([s.position_w[1] for s in track])
    assert abs(ys[-1]) < 0.05 and np.abs(ys[-500:]).max() < 0.1
    assert abs(math.remainder(track[-1].yaw, 2 * math.pi)) < 0.01
    lateral = [np.linalg.norm(s.acceleration_w) for s in track]
    assert max(lateral) <= plane.config.max_lateral_acceleration + 1e-9


def test_l1_converges_onto_a_circle():
    radius, speed = 25.0, 10.0
    plane = FixedWing(FixedWingConfig(cruise_speed=speed))
    plane.reset(np.array([radius + 8.0, 0.0, 10.0]), math.pi / 2)  # 8 m outside

    def on_circle(state):
        angle = math.atan2(state.position_w[1], state.position_w[0]) + speed * 1.0 / radius
        ahead = np.array([radius * math.cos(angle), radius * math.sin(angle), 10.0])
        velocity = speed * np.array([-math.sin(angle), math.cos(angle), 0.0])
        return Reference(ahead, velocity, np.zeros(3), ahead, 0.0)

    track = fly(plane, on_circle, 60.0)
    radii = np.array([np.hypot(*s.position_w[:2]) for s in track])
    assert np.abs(radii[-1000:] - radius).max() < 0.3
    # on the circle the law asks for the centripetal acceleration V² / R
    assert np.linalg.norm(track[-1].acceleration_w) == pytest.approx(speed**2 / radius, rel=0.05)


def test_speed_band_and_altitude_hold():
    plane = FixedWing()
    plane.reset(np.array([0.0, 0.0, 10.0]), 0.0)
    fast = Reference(np.zeros(3), np.array([30.0, 0, 0]), np.zeros(3),
                     np.array([100.0, 0, 10.0]), 0.0)
    for _ in range(1000):
        state = plane.step(fast)
    assert state.velocity_w[0] == pytest.approx(12.0)
    assert state.position_w[2] == 10.0
    ahead = state.position_w + np.array([50.0, 0, 0])
    slow = Reference(np.zeros(3), np.zeros(3), np.zeros(3), ahead, 0.0)
    for _ in range(1000):
        state = plane.step(slow)
    assert np.linalg.norm(state.velocity_w) == pytest.approx(8.0)


def test_l1_law_sign_and_magnitude():
    # target 90° to the left at distance L1: a = 2 V² / L1
    assert l1_lateral_acceleration(np.zeros(2), 0.0, 10.0, np.array([0.0, 5.0])) == \
        pytest.approx(40.0)
    assert l1_lateral_acceleration(np.zeros(2), 0.0, 10.0, np.array([5.0, 0.0])) == \
        pytest.approx(0.0)
    assert l1_lateral_acceleration(np.zeros(2), 0.0, 10.0, np.array([3.0, -3.0])) < 0
