import math

import numpy as np
import pytest

from pilot.geometry.frames import (
    R_BODY_OPTICAL,
    check_rotation,
    look_at,
    rotation_from_euler,
    rotation_z,
)


def test_optical_axes_in_the_body_frame():
    # optical z (forward) is body x; optical x (right) is body -y; optical y (down) is -z
    np.testing.assert_array_equal(R_BODY_OPTICAL @ [0, 0, 1], [1, 0, 0])
    np.testing.assert_array_equal(R_BODY_OPTICAL @ [1, 0, 0], [0, -1, 0])
    np.testing.assert_array_equal(R_BODY_OPTICAL @ [0, 1, 0], [0, 0, -1])
    check_rotation(R_BODY_OPTICAL)


def test_euler_matches_composition_and_is_a_rotation():
    r = rotation_from_euler(0.1, -0.2, 0.7)
    check_rotation(r)
    np.testing.assert_allclose(rotation_from_euler(0, 0, 0.7), rotation_z(0.7))
    # pitch up by +θ about body y turns the nose down in this right-handed z-up frame
    nose = rotation_from_euler(0.0, 0.3, 0.0) @ [1, 0, 0]
    assert nose[2] == pytest.approx(-math.sin(0.3))


def test_look_at_points_body_x_and_keeps_y_level():
    r = look_at([3.0, 4.0, 0.0])
    np.testing.assert_allclose(r[:, 0], [0.6, 0.8, 0.0])
    assert r[2, 1] == pytest.approx(0.0)  # no roll
    check_rotation(r)
    with pytest.raises(ValueError, match="vertical"):
        look_at([0, 0, 1.0])
    with pytest.raises(ValueError, match="non-zero"):
        look_at([0, 0, 0])


def test_check_rotation_refuses_non_rotations():
    with pytest.raises(ValueError, match="proper rotation"):
        check_rotation(np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(ValueError, match="finite"):
        check_rotation(np.full((3, 3), np.nan))
