"""What the vehicle's depth camera has seen: the expert's ``knowledge="seen"``.

The privileged expert plans with every obstacle of the arena, including the parts of a wall
its camera has never shown, so at a wall whose opening is out of view its plan turns toward
the opening: a label that a depth-only student cannot imitate. :class:`SeenSurface` keeps
the part of the privileged surface point cloud that the episode's depth frames have shown
so far; the expert then builds its half-spaces and its guide from that part alone, unknown
space counting as free (the optimistic rule of EGO-Planner's map, ``pilot.mapping``).

A cloud point counts as seen when, in one depth frame, it projects into the image, lies
within ``[min_range, max_range)`` of the camera, and is not hidden: its z-depth is at most
the pixel's depth plus ``tolerance_m`` + 3 σ_z of the stereo noise there (a point on the
visible surface passes; one behind a nearer surface does not, unless it lies within that
tolerance behind it — at 6 m, 0.5 m: a 0.2 m wall's back face counts as seen). A pixel with
no return or a dropout shows nothing. Seen stays seen for the rest of the episode (the
map's memory, longer than the student's k-frame history).

Frames: world (x forward, y left, z up, m); the camera's optical frame is OpenCV's, its pose
the body pose composed with :class:`pilot.sensors.depth.DepthCamera`'s extrinsics.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from pilot.geometry.bounds import Bounds
from pilot.sensors.depth import NATIVE_FX, DepthCamera


class SeenSurface:
    """The seen part of an arena's surface point cloud, and the scene the guide searches.

    It stands in for the :class:`pilot.world.Arena` in :func:`pilot.expert.guide.grid_path`
    (``bounds``, ``obstacles``, ``sdf``).

    Args:
        cloud_w: float[N, 3] the arena's privileged surface points (world, m).
        bounds: the arena's bounds.
        camera: the depth camera at the observation's resolution.
        spacing_m: the cloud's spacing (each surface point within it of a cloud point).
        tolerance_m: the occlusion test's depth tolerance (m).
    """

    def __init__(self, cloud_w: np.ndarray, bounds: Bounds, camera: DepthCamera,
                 spacing_m: float, tolerance_m: float = 0.1) -> None:
        self.cloud_w = np.asarray(cloud_w, dtype=float).reshape(-1, 3)
        self.bounds, self.camera = bounds, camera
        self.spacing_m, self.tolerance_m = float(spacing_m), float(tolerance_m)
        self.seen = np.zeros(len(self.cloud_w), dtype=bool)
        self._tree: cKDTree | None = None

    @property
    def points_w(self) -> np.ndarray:
        """float[M, 3] the seen points, in cloud order."""
        return self.cloud_w[self.seen]

    @property
    def obstacles(self) -> bool:
        """Whether any point has been seen (``grid_path`` asks the arena the same)."""
        return bool(self.seen.any())

    def update(self, depth_m: np.ndarray, position_w: np.ndarray,
               rotation_wb: np.ndarray) -> np.ndarray:
        """Mark what one depth frame shows; return float[Q, 3] the points newly seen.

        Args:
            depth_m: float[H, W] z-depth frame (m), the camera's resolution.
            position_w, rotation_wb: the body pose it was rendered from.
        """
        camera, k = self.camera, self.camera.intrinsics
        origin, r_wo = camera.pose(position_w, rotation_wb)
        candidates = np.flatnonzero(~self.seen)
        q = (self.cloud_w[candidates] - origin) @ r_wo  # optical frame
        z = q[:, 2]
        ahead = (z >= camera.min_range_m) & (z < camera.max_range_m)
        candidates, q, z = candidates[ahead], q[ahead], z[ahead]
        u = np.rint(k.fx * q[:, 0] / z + k.cx).astype(np.int64)
        v = np.rint(k.fy * q[:, 1] / z + k.cy).astype(np.int64)
        inside = (u >= 0) & (u < k.width) & (v >= 0) & (v < k.height)
        candidates, z, u, v = candidates[inside], z[inside], u[inside], v[inside]
        pixel = np.asarray(depth_m, dtype=float)[v, u]
        returned = (pixel > 0) & (pixel < camera.max_range_m)
        sigma = pixel**2 * camera.disparity_noise_px / (NATIVE_FX * camera.baseline_m)
        visible = returned & (z <= pixel + self.tolerance_m + 3.0 * sigma)
        return self.mark(candidates[visible])

    def mark(self, index: np.ndarray) -> np.ndarray:
        """Mark the cloud points int[Q] ``index`` seen; return float[Q, 3] them."""
        if len(index):
            self.seen[index] = True
            self._tree = cKDTree(self.points_w)
        return self.cloud_w[index]

    def sdf(self, points_w: np.ndarray) -> np.ndarray:
        """float[P]: distance (m) from each point to the seen surface; ``inf`` when nothing
        has been seen. From the nearest seen point at distance r: √(max(r² − s²/2, 0)),
        s the spacing — the distance to a face sampled every s can exceed the true one by
        at most the s/√2 a foot may lie from its nearest sample, and this removes it (at
        0.4 m, 2 cm; subtracting s/2 flat closed 1.06 m openings to the guide's 0.4 m
        clearance). Unsigned: unknown space, and the inside of an obstacle seen from one
        side only, are not negative."""
        points_w = np.asarray(points_w, dtype=float)
        if self._tree is None:
            return np.full(len(points_w), np.inf)
        distance, _ = self._tree.query(points_w)
        return np.sqrt(np.maximum(distance**2 - 0.5 * self.spacing_m**2, 0.0))


def blocks(points: np.ndarray, polyline: np.ndarray, clearance_m: float) -> bool:
    """Whether any of float[Q, n] ``points`` lies within ``clearance_m`` of the polyline
    float[P, n] (P ≥ 2)."""
    if len(points) == 0 or len(polyline) < 2:
        return False
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    t = np.einsum("qpn,pn->qp", points[:, None, :] - a, ab) / np.maximum(
        np.einsum("pn,pn->p", ab, ab), 1e-12)
    foot = a + np.clip(t, 0.0, 1.0)[..., None] * ab  # [Q, P, n]
    return bool((np.linalg.norm(points[:, None, :] - foot, axis=-1) < clearance_m).any())
