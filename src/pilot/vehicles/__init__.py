"""Vehicle models and their trackers: quadrotor (SE(3) geometric control or point mass) and
fixed-wing (unicycle + L1 guidance)."""

from pilot.vehicles.base import Reference, Vehicle, VehicleState
from pilot.vehicles.fixedwing import FixedWing, FixedWingConfig
from pilot.vehicles.quadrotor import Quadrotor, QuadrotorConfig


def make_vehicle(platform: str, **options) -> Vehicle:
    """The vehicle of a platform; ``options`` are its config's fields."""
    if platform == "quadrotor":
        return Quadrotor(QuadrotorConfig(**options))
    if platform == "fixedwing":
        return FixedWing(FixedWingConfig(**options))
    raise ValueError(f"unknown platform {platform!r}; choose one of: quadrotor, fixedwing")


__all__ = ["FixedWing", "FixedWingConfig", "Quadrotor", "QuadrotorConfig", "Reference",
           "Vehicle", "VehicleState", "make_vehicle"]
