"""The depth camera's model as the baselines' maps need it (intrinsics and extrinsics of
:class:`pilot.sensors.DepthCamera` at the observation's resolution)."""

from __future__ import annotations

from pilot.mapping.voxel import CameraModel
from pilot.sensors.depth import DepthCamera


def camera_model(platform: str, depth_shape: tuple[int, int]) -> CameraModel:
    """The :class:`CameraModel` of ``platform``'s depth camera at ``depth_shape`` (rows,
    cols)."""
    camera = DepthCamera.for_platform(platform, height=depth_shape[0], width=depth_shape[1])
    k = camera.intrinsics
    return CameraModel(k.fx, k.fy, k.cx, k.cy, k.height, k.width,
                       tuple(camera.translation_b), tuple(map(tuple, camera.rotation_bo)))
