"""PILOT: privileged imitation learning for end-to-end, vision-based UAV motion planning."""

__version__ = "0.1.0"
