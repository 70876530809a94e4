"""Maps that non-privileged planners build from their own sensors (depth + odometry)."""

from pilot.mapping.voxel import EGO_MAP, NAVRL_MAP, CameraModel, MapConfig, VoxelMap

__all__ = ["EGO_MAP", "NAVRL_MAP", "CameraModel", "MapConfig", "VoxelMap"]
