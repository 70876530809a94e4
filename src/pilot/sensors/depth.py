"""A simulated Intel RealSense D435i depth camera (docs/design.md §6).

The camera is a pinhole model whose intrinsics are the D435i's 848×480 ones scaled to the
*network resolution* (default 64×112, rows × cols), so the full-size image is never made.
Images are rendered by exact ray casting against the arena's primitives
(:func:`pilot.world.kernels.render_distances`).

Pixel values are **z-depth** in metres (distance along the optical axis, as a RealSense
reports it), float32[H, W]:

- ``max_range``: no return within range;
- ``0``: invalid, i.e. closer than ``min_range`` or (noise on) a stereo dropout — the
  RealSense's own "no data" value;
- otherwise the depth, with Gaussian disparity noise when a generator is given:
  ``σ_z = z² σ_d / (f B)`` with the native focal length ``f``, baseline ``B`` = 50 mm and
  ``σ_d`` = 0.08 px, plus a 1 % dropout.

Frames: world (x forward, y left, z up), body (same axes, x along the camera), optical
(OpenCV: z forward, x right, y down). ``rotation_wb`` maps body to world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pilot.domain import bounded, check_domains
from pilot.errors import ConfigError
from pilot.geometry.frames import R_BODY_OPTICAL, check_rotation
from pilot.validation import check_choice, field_vector
from pilot.world import Arena, kernels

NATIVE_WIDTH, NATIVE_HEIGHT = 848, 480
NATIVE_FX = NATIVE_FY = 424.2
NATIVE_CX, NATIVE_CY = 423.4, 240.0
#: Sensor range per platform (m): the D435i's ~7 m, and a platform-scaled 30 m for the
#: fixed-wing, whose ~6 m turn radius at 10 m/s needs more warning (docs/design.md §6).
PLATFORM_RANGE_M = {"quadrotor": 7.0, "fixedwing": 30.0}
#: the largest image side the intrinsics take (px)
MAX_PIXELS = 4096
FOCAL_NOTE = "f = side / (2 tan(FOV/2)): 1e5 px is a ~2° field of view at 4096 px"
CENTRE_NOTE = "the principal point lies on the sensor, whose pixel edges are at −0.5 … side − 0.5"
SIZE_NOTE = "every frame casts one ray per pixel: 4096 a side is 16 M rays"


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels; pixel (row v, col u) has its centre at (u, v)."""

    fx: float = bounded(gt=0, le=1e5, unit="px", kind="physical", note=FOCAL_NOTE)
    fy: float = bounded(gt=0, le=1e5, unit="px", kind="physical", note=FOCAL_NOTE)
    cx: float = bounded(ge=-0.5, le=MAX_PIXELS - 0.5, unit="px", kind="physical",
                        note=CENTRE_NOTE)
    cy: float = bounded(ge=-0.5, le=MAX_PIXELS - 0.5, unit="px", kind="physical",
                        note=CENTRE_NOTE)
    width: int = bounded(ge=1, le=MAX_PIXELS, unit="px", kind="computational",
                         note=SIZE_NOTE)
    height: int = bounded(ge=1, le=MAX_PIXELS, unit="px", kind="computational",
                          note=SIZE_NOTE)

    def __post_init__(self) -> None:
        check_domains(self)


class DepthCamera:
    """The D435i depth model at a network resolution.

    Args:
        height, width: image size in pixels (rows, cols).
        max_range_m, min_range_m: the valid depth range (m); 7 m for the quadrotor, 30 m for
            the platform-scaled fixed-wing sensor.
        translation_b: float[3] camera centre in the body frame (m).
        rotation_bo: float[3, 3] optical-to-body rotation (default: looking along body x).
        disparity_noise_px, baseline_m, dropout: the noise model's parameters.
    """

    def __init__(
        self,
        height: int = 64,
        width: int = 112,
        max_range_m: float = 7.0,
        min_range_m: float = 0.2,
        translation_b: tuple[float, float, float] = (0.08, 0.0, 0.0),
        rotation_bo: np.ndarray = R_BODY_OPTICAL,
        disparity_noise_px: float = 0.08,
        baseline_m: float = 0.05,
        dropout: float = 0.01,
    ) -> None:
        if not (isinstance(height, int) and isinstance(width, int) and height > 0 and width > 0):
            raise ConfigError(f"image size must be positive integers, got {height}×{width}")
        if not 0 <= min_range_m < max_range_m < np.inf:
            raise ConfigError(f"need 0 ≤ min_range_m < max_range_m < inf, got {min_range_m}, "
                              f"{max_range_m}")
        if not 0 <= dropout < 1 or disparity_noise_px < 0 or baseline_m <= 0:
            raise ConfigError("noise parameters: need 0 ≤ dropout < 1, disparity_noise_px ≥ 0 "
                              "and baseline_m > 0")
        self.max_range_m, self.min_range_m = float(max_range_m), float(min_range_m)
        self.translation_b = field_vector(translation_b, "translation_b", 3)
        self.rotation_bo = check_rotation(rotation_bo, "rotation_bo")
        self.disparity_noise_px, self.baseline_m = float(disparity_noise_px), float(baseline_m)
        self.dropout = float(dropout)
        sx, sy = width / NATIVE_WIDTH, height / NATIVE_HEIGHT
        self.intrinsics = Intrinsics(NATIVE_FX * sx, NATIVE_FY * sy, (NATIVE_CX + 0.5) * sx - 0.5,
                                     (NATIVE_CY + 0.5) * sy - 0.5, width, height)
        k = self.intrinsics
        u, v = np.meshgrid(np.arange(width), np.arange(height))
        rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u, float)], -1)
        self._rays_o = rays  # float[H, W, 3], z = 1: depth × ray = the optical-frame point
        norm = np.linalg.norm(rays, axis=-1)
        self._directions_o = np.ascontiguousarray(rays / norm[..., None])
        #: float[H, W]: z-depth per metre along each pixel's ray (the cosine to the axis).
        self.z_per_metre = 1.0 / norm

    @classmethod
    def for_platform(cls, platform: str, **options) -> DepthCamera:
        """The camera of a platform (its range from ``PLATFORM_RANGE_M``); ``options`` as
        for the constructor."""
        check_choice(platform, PLATFORM_RANGE_M, "platform")
        return cls(max_range_m=PLATFORM_RANGE_M[platform], **options)

    @property
    def shape(self) -> tuple[int, int]:
        """(H, W)."""
        return self.intrinsics.height, self.intrinsics.width

    def pose(self, position_w: np.ndarray, rotation_wb: np.ndarray) -> tuple[np.ndarray,
                                                                            np.ndarray]:
        """Camera centre float[3] (world) and optical-to-world rotation float[3, 3]."""
        p = field_vector(position_w, "position_w", 3)
        r_wb = check_rotation(rotation_wb, "rotation_wb")
        return p + r_wb @ self.translation_b, r_wb @ self.rotation_bo

    def pixel_rays(self, position_w: np.ndarray, rotation_wb: np.ndarray) -> tuple[np.ndarray,
                                                                                  np.ndarray]:
        """Camera centre float[3] and unit ray directions float[H·W, 3] (world, row-major
        over pixels) of a body pose."""
        origin, r_wo = self.pose(position_w, rotation_wb)
        return origin, self._directions_o.reshape(-1, 3) @ r_wo.T

    def render(self, arena: Arena, position_w: np.ndarray, rotation_wb: np.ndarray,
               rng: np.random.Generator | None = None) -> np.ndarray:
        """Depth image seen from a body pose: float32[H, W] z-depth (m); see the module doc.

        Args:
            arena: the scene.
            position_w: float[3] body position (m, world).
            rotation_wb: float[3, 3] body-to-world rotation.
            rng: when given, the stereo noise and dropout are drawn from it (a fixed number
                of draws per frame, so a seeded trial replays exactly).
        """
        origin, r_wo = self.pose(position_w, rotation_wb)
        k = self.intrinsics
        depth = kernels.render_depth(origin, r_wo, self._directions_o, self.z_per_metre,
                                     *arena.packed, k.fx, k.fy, k.cx, k.cy, self.min_range_m,
                                     self.max_range_m)
        if rng is None:
            return depth
        noise = rng.standard_normal(depth.shape, dtype=np.float32)
        dropped = rng.random(depth.shape, dtype=np.float32) < self.dropout
        valid = (depth > 0) & (depth < self.max_range_m)
        sigma = depth**2 * np.float32(self.disparity_noise_px / (NATIVE_FX * self.baseline_m))
        z = np.where(valid, depth + sigma * noise, depth)
        z[valid & (z >= self.max_range_m)] = self.max_range_m
        z[valid & (dropped | (z < self.min_range_m))] = 0.0
        return z

    def project(self, points_w: np.ndarray, position_w: np.ndarray,
                rotation_wb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Where world points fall in the image of a body pose: pixel coordinates
        float[N, 2] (u, v: column and row, px; pixel (v, u) has its centre there) and z-depth
        float[N] (m; ≤ 0 behind the camera, where u, v mean nothing)."""
        points = np.asarray(points_w, dtype=np.float64).reshape(-1, 3)
        origin, r_wo = self.pose(position_w, rotation_wb)
        optical = (points - origin) @ r_wo  # each row: r_woᵀ (p − o), the optical frame
        z = optical[:, 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            k = self.intrinsics
            uv = np.stack([k.fx * optical[:, 0] / z + k.cx, k.fy * optical[:, 1] / z + k.cy], -1)
        return uv, z

    def unproject(self, depth: np.ndarray, position_w: np.ndarray,
                  rotation_wb: np.ndarray, stride: int = 1) -> np.ndarray:
        """World points of a depth image: float[h·w, 3] (m), row-major over the pixels of
        every ``stride``-th row and column (h = ⌈H / stride⌉, w = ⌈W / stride⌉); NaN where
        the pixel has no return (``≥ max_range``) or is invalid (``≤ 0`` or non-finite)."""
        z = np.asarray(depth, dtype=np.float64)
        if z.shape != self.shape:
            raise ConfigError(f"depth must have shape {self.shape}, got {z.shape}")
        z, rays = z[::stride, ::stride], self._rays_o[::stride, ::stride]
        origin, r_wo = self.pose(position_w, rotation_wb)
        valid = np.isfinite(z) & (z > 0) & (z < self.max_range_m)
        points = origin + (rays * np.where(valid, z, 0.0)[..., None]).reshape(-1, 3) @ r_wo.T
        points[~valid.reshape(-1)] = np.nan
        return points
