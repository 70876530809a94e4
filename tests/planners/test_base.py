"""The observation's heading frame: yaw only, gravity-aligned, consistent with the body."""

from __future__ import annotations

import numpy as np

from pilot.geometry.frames import rotation_from_euler
from pilot.planners.base import Observation


def test_heading_frame_drops_roll_and_pitch():
    r_wb = rotation_from_euler(0.2, -0.3, 1.1)  # roll, pitch, yaw
    v_w, goal_w, p_w = np.array([1.0, 2.0, -0.5]), np.array([20.0, 1.0, 1.5]), np.ones(3)
    obs = Observation(0.0, np.zeros((1, 2, 2)), r_wb.T @ v_w, np.zeros(3),
                      r_wb.T @ (goal_w - p_w), p_w, r_wb)
    r_wh = obs.rotation_wh
    np.testing.assert_allclose(r_wh[:, 2], [0, 0, 1], atol=1e-12)  # gravity-aligned
    np.testing.assert_allclose(np.arctan2(r_wh[1, 0], r_wh[0, 0]), 1.1, atol=1e-9)
    np.testing.assert_allclose(r_wh @ obs.velocity_h, v_w, atol=1e-12)
    np.testing.assert_allclose(r_wh @ obs.goal_h, goal_w - p_w, atol=1e-12)
