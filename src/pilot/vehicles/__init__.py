"""Vehicle models and their trackers: quadrotor (SE(3) geometric control or point mass) and
fixed-wing (unicycle + L1 guidance)."""

from pilot.validation import check_choice, coerce_options, make_options
from pilot.vehicles.base import Reference, Vehicle, VehicleState
from pilot.vehicles.fixedwing import FixedWing, FixedWingConfig
from pilot.vehicles.quadrotor import Quadrotor, QuadrotorConfig

#: platform → (vehicle class, its config dataclass)
VEHICLES = {"quadrotor": (Quadrotor, QuadrotorConfig), "fixedwing": (FixedWing, FixedWingConfig)}


def vehicle_options(platform: str, options: dict) -> dict:
    """``options`` of a platform's vehicle config, coerced to their field types and checked
    (a bad one is a ConfigError naming it)."""
    check_choice(platform, VEHICLES, "platform")
    config = VEHICLES[platform][1]
    coerced = coerce_options(config, options, f"{platform} vehicle")
    config(**coerced)
    return coerced


def make_vehicle(platform: str, **options) -> Vehicle:
    """The vehicle of a platform; ``options`` are its config's fields, typed values or
    strings coerced by field type (:func:`pilot.validation.coerce_options`)."""
    check_choice(platform, VEHICLES, "platform")
    vehicle, config = VEHICLES[platform]
    return vehicle(make_options(config, options, f"{platform} vehicle"))


__all__ = ["FixedWing", "FixedWingConfig", "Quadrotor", "QuadrotorConfig", "Reference",
           "Vehicle", "VehicleState", "make_vehicle", "vehicle_options"]
