"""Frames and rotations.

World: x forward (start → goal), y left, z up. Body: x forward (camera axis), y left, z up.
Camera optical frame (OpenCV): z forward, x right, y down. A rotation ``R_ab`` maps
vectors from frame b to frame a: ``v_a = R_ab @ v_b``.
"""

from __future__ import annotations

import numpy as np

#: Optical-frame axes expressed in the body frame (columns): x_c = −y_b, y_c = −z_b, z_c = x_b.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])


def rotation_z(yaw_rad: float) -> np.ndarray:
    """Rotation about +z by ``yaw_rad``: float[3, 3]."""
    c, s = np.cos(yaw_rad), np.sin(yaw_rad)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def rotation_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> np.ndarray:
    """``R_wb`` from ZYX (yaw, then pitch, then roll) Euler angles: float[3, 3]."""
    cr, sr = np.cos(roll_rad), np.sin(roll_rad)
    cp, sp = np.cos(pitch_rad), np.sin(pitch_rad)
    r_x = np.array([[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]])
    r_y = np.array([[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]])
    return rotation_z(yaw_rad) @ r_y @ r_x


def look_at(forward_w: np.ndarray) -> np.ndarray:
    """``R_wb`` with body x along ``forward_w`` and body y level (no roll): float[3, 3].

    Raises:
        ValueError: if ``forward_w`` is zero, non-finite or vertical.
    """
    x = np.asarray(forward_w, dtype=float).reshape(3)
    norm = np.linalg.norm(x)
    if not np.isfinite(norm) or norm == 0.0:
        raise ValueError(f"look_at needs a finite, non-zero direction, got {forward_w}")
    x = x / norm
    y = np.cross([0.0, 0.0, 1.0], x)
    if np.linalg.norm(y) < 1e-9:
        raise ValueError("look_at direction is vertical; the yaw is undefined")
    y /= np.linalg.norm(y)
    return np.column_stack([x, y, np.cross(x, y)])


def check_rotation(rotation: np.ndarray, name: str = "rotation") -> np.ndarray:
    """Return ``rotation`` as float[3, 3] after checking it is a finite proper rotation."""
    r = np.asarray(rotation, dtype=float)
    if r.shape != (3, 3) or not np.all(np.isfinite(r)):
        raise ValueError(f"{name} must be a finite 3×3 matrix, got shape {r.shape}")
    if np.abs(r.T @ r - np.eye(3)).max() > 1e-6 or np.linalg.det(r) < 0:
        raise ValueError(f"{name} is not a proper rotation matrix")
    return r
