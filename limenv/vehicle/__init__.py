"""LIM metro car: configuration, rigid-body/spring assembly, constant matrices, train layout."""

from limenv.vehicle.assembly import (
    MOTIONS,
    Assembly,
    CoordinateStiffness,
    RigidBody,
    SpringDamper,
    assemble,
)
from limenv.vehicle.car import BODY_NAMES, CarModel, build_car, split_wheel_loads, sprung_mass_car
from limenv.vehicle.config import LOAD_CASES, TrainConfig, VehicleConfig
from limenv.vehicle.modes import RigidTrackModes, rigid_track_modes

__all__ = ["BODY_NAMES", "LOAD_CASES", "MOTIONS", "Assembly", "CarModel", "CoordinateStiffness",
           "RigidBody", "RigidTrackModes", "SpringDamper", "TrainConfig", "VehicleConfig",
           "assemble", "build_car", "rigid_track_modes", "split_wheel_loads", "sprung_mass_car"]
