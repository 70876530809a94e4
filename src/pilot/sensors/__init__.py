"""Onboard sensors: the simulated D435i depth camera."""

from pilot.sensors.depth import DepthCamera, Intrinsics

__all__ = ["DepthCamera", "Intrinsics"]
