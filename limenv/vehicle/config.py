"""LIM metro car and train configuration (paper Table 1 and Sec. 3.1; docs/MODEL.md "LIM vehicle").

Stiffness and damping are per spring: the primary values act on one side of one wheelset, the
secondary values on one side of one bogie (docs/MODEL.md decision). Geometry follows our axes
(x forward, y left, z up) with the heights of Table 1 read as:

- h1: car-body centre of gravity above the secondary suspension (the car-body end of the
  secondary springs lies h1 below the car-body CG);
- h2: secondary suspension above the bogie centre of gravity (the bogie end of the secondary
  springs lies h2 above the bogie CG);
- h3: bogie centre of gravity above the primary lateral springs, which act at axle height on the
  wheelset centre (paper Eq. 8: the wheelset end of the lateral spring has no roll term).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from limenv import validation as v
from limenv.lim import LimConfig

LOAD_CASES = ("AW0", "AW2")  # tare, crush


@dataclass(frozen=True)
class VehicleConfig:
    """One LIM car; defaults are the paper case (Table 1, crush load AW2 as listed)."""

    length: float = 18.37  # car length over couplers L [m] (Table 1)
    bogie_half_spacing: float = 5.57  # s, half of 2s = 11.14 m bogie-centre distance [m]
    wheelbase_half: float = 1.0  # d, half of 2d = 2.0 m wheelbase [m]
    primary_half_spacing: float = 0.575  # a, half of 2a = 1.15 m, primary springs at y = +-a [m]
    secondary_half_spacing: float = 0.78  # b, half of 2b = 1.56 m, secondary springs at y = +-b [m]
    # b0 (B in the paper's notation), half the distance of the wheel-rail contact points of a
    # centred wheelset: gauge 1435 mm plus the railhead width, 2 b0 = 1.493 m, the creep contact's ``CreepContact.half_spacing``; the one
    # contact geometry of the vertical contact, the roll, the cross-level and creep
    # (docs/CONTACT.md) [m]
    contact_half_spacing: float = 0.7465
    h1: float = 0.64  # car-body CG above the secondary suspension [m] (Table 1)
    h2: float = 0.46  # secondary suspension above the bogie CG [m] (Table 1)
    h3: float = 0.085  # bogie CG above the primary lateral springs / axle [m] (Table 1)

    car_body_mass: float = 33.45e3  # M_c, crush load AW2 [kg] (Table 1)
    car_body_roll_inertia: float = 35.0e3  # J_c,theta at AW2 [kg m^2] (Table 1)
    car_body_pitch_inertia: float = 150.0e3  # J_c,phi at AW2 [kg m^2] (Table 1)
    car_body_yaw_inertia: float = 145.0e3  # J_c,psi at AW2 [kg m^2] (Table 1)
    bogie_mass: float = 2.85e3  # M_t [kg] (Table 1)
    bogie_roll_inertia: float = 0.7e3  # [kg m^2] (Table 1)
    bogie_pitch_inertia: float = 0.6e3  # [kg m^2] (Table 1)
    bogie_yaw_inertia: float = 0.8e3  # [kg m^2] (Table 1)
    wheelset_mass: float = 1.15e3  # m_w [kg] (Table 1)
    wheelset_roll_inertia: float = 1.12e3  # J_w [kg m^2] (Table 1)

    primary_vertical_stiffness: float = 2000e3  # k1v per spring [N/m] (Table 1)
    primary_lateral_stiffness: float = 14000e3  # k1h per spring [N/m] (Table 1)
    secondary_vertical_stiffness: float = 300e3  # k2v per spring [N/m] (Table 1)
    secondary_lateral_stiffness: float = 250e3  # k2h per spring [N/m] (Table 1)
    primary_vertical_damping: float = 100e3  # c1v per damper [N s/m] (Table 1)
    primary_lateral_damping: float = 700e3  # c1h per damper [N s/m] (Table 1)
    secondary_vertical_damping: float = 30e3  # c2v per damper [N s/m] (Table 1)
    secondary_lateral_damping: float = 25e3  # c2h per damper [N s/m] (Table 1)
    # longitudinal stiffness of the same springs: only the free wheelset yaw of the creep
    # contact uses them (the paper's wheelsets have no yaw DOF and Table 1 gives none).
    # Assumed isotropic in the horizontal plane (rubber primary springs, air/coil secondary
    # springs without yaw dampers): k1x = k1h, k2x = k2h, no longitudinal dampers.
    primary_longitudinal_stiffness: float = 14000e3  # k1x per spring [N/m] (assumed = k1h)
    primary_longitudinal_damping: float = 0.0  # c1x per spring [N s/m] (assumed)
    secondary_longitudinal_stiffness: float = 250e3  # k2x per spring [N/m] (assumed = k2h)
    secondary_longitudinal_damping: float = 0.0  # c2x per spring [N s/m] (assumed)

    axle_load_crush: float = 109.38e3  # average static axle load, AW2 [N] (paper Sec. 3.1)
    axle_load_tare: float = 74.95e3  # average static axle load, AW0 [N] (paper Sec. 3.1)
    gravity: float = 9.81  # [m/s^2]
    lim: LimConfig = field(default_factory=LimConfig)  # motor at each bogie centre

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        for name in ("length", "bogie_half_spacing", "wheelbase_half", "primary_half_spacing",
                     "secondary_half_spacing", "contact_half_spacing", "car_body_mass",
                     "car_body_roll_inertia", "car_body_pitch_inertia", "car_body_yaw_inertia",
                     "bogie_mass", "bogie_roll_inertia", "bogie_pitch_inertia",
                     "bogie_yaw_inertia", "wheelset_mass", "wheelset_roll_inertia",
                     "primary_vertical_stiffness", "primary_lateral_stiffness",
                     "secondary_vertical_stiffness", "secondary_lateral_stiffness",
                     "axle_load_crush", "axle_load_tare", "gravity"):
            v.positive(name, getattr(self, name))
        for name in ("h1", "h2", "h3", "primary_vertical_damping", "primary_lateral_damping",
                     "secondary_vertical_damping", "secondary_lateral_damping",
                     "primary_longitudinal_stiffness", "primary_longitudinal_damping",
                     "secondary_longitudinal_stiffness", "secondary_longitudinal_damping"):
            v.non_negative(name, getattr(self, name))
        v.in_range("wheelbase_half", self.wheelbase_half, 0.0, self.bogie_half_spacing,
                   lo_open=True, hi_open=True)
        v.in_range("bogie_half_spacing", self.bogie_half_spacing, 0.0,
                   0.5 * self.length - self.wheelbase_half, lo_open=True)
        v.in_range("axle_load_tare", self.axle_load_tare, 0.0, self.axle_load_crush,
                   lo_open=True)
        if self.car_body_mass_for("AW0") <= 0.0:
            raise ValueError("axle_load_crush - axle_load_tare must be < car_body_mass*gravity/4; "
                             f"got {self.axle_load_crush - self.axle_load_tare!r} N")
        if not isinstance(self.lim, LimConfig):
            raise ValueError(f"lim must be a LimConfig, got {type(self.lim).__name__}")

    def car_body_mass_for(self, load: str) -> float:
        """Car-body mass of a load case [kg]; AW0 keeps the paper's axle-load difference exact:
        M_c(AW0) = M_c(AW2) - 4 (P_crush - P_tare) / g (docs/MODEL.md)."""
        v.one_of("load", load, LOAD_CASES)
        if load == "AW2":
            return self.car_body_mass
        return self.car_body_mass - 4.0 * (self.axle_load_crush - self.axle_load_tare) / self.gravity

    def car_body_inertia_for(self, load: str) -> tuple[float, float, float]:
        """(roll, pitch, yaw) car-body inertias of a load case, scaled with the mass [kg m^2]."""
        r = self.car_body_mass_for(load) / self.car_body_mass
        return (r * self.car_body_roll_inertia, r * self.car_body_pitch_inertia,
                r * self.car_body_yaw_inertia)

    def car_mass(self, load: str) -> float:
        """Car body + 2 bogies + 4 wheelsets [kg]."""
        return self.car_body_mass_for(load) + 2.0 * self.bogie_mass + 4.0 * self.wheelset_mass

    def axle_offsets(self) -> np.ndarray:
        """x of wheelsets 0..3 from the car centre, front to rear [m]: +s+d, +s-d, -s+d, -s-d."""
        s, d = self.bogie_half_spacing, self.wheelbase_half
        return np.array([s + d, s - d, -s + d, -s - d])

    def bogie_offsets(self) -> np.ndarray:
        """x of the front and rear bogie centres (= motor centres) from the car centre [m]."""
        return np.array([self.bogie_half_spacing, -self.bogie_half_spacing])


@dataclass(frozen=True)
class TrainConfig:
    """A train of identical cars coupled only kinematically (paper: no coupler stiffness).

    Positions are along x (running direction) from the train's front position ``x_front``,
    the front end of the first car; cars follow at the car length.
    """

    n_cars: int = 4  # (paper Sec. 3.1)
    car: VehicleConfig = field(default_factory=VehicleConfig)

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        v.integer("n_cars", self.n_cars, 1)
        if not isinstance(self.car, VehicleConfig):
            raise ValueError(f"car must be a VehicleConfig, got {type(self.car).__name__}")

    @property
    def car_spacing(self) -> float:
        """Distance between car centres = car length [m]."""
        return self.car.length

    @property
    def length(self) -> float:
        """Train length [m]."""
        return self.n_cars * self.car.length

    def car_centres(self, x_front: float) -> np.ndarray:
        """x of each car centre [m], shape (n_cars,)."""
        x_front = v.in_range("x_front", x_front, -math.inf, math.inf)
        return x_front - 0.5 * self.car.length - self.car_spacing * np.arange(self.n_cars)

    def axle_positions(self, x_front: float) -> np.ndarray:
        """x of every wheelset [m], shape (n_cars, 4), front to rear within each car."""
        return self.car_centres(x_front)[:, None] + self.car.axle_offsets()[None, :]

    def bogie_positions(self, x_front: float) -> np.ndarray:
        """x of every bogie centre [m], shape (n_cars, 2)."""
        return self.car_centres(x_front)[:, None] + self.car.bogie_offsets()[None, :]

    def motor_positions(self, x_front: float) -> np.ndarray:
        """x of every motor centre [m], shape (n_cars, 2); each motor sits at its bogie centre."""
        return self.bogie_positions(x_front)

    def weight(self, load: str) -> float:
        """Train weight [N]."""
        return self.n_cars * self.car.car_mass(load) * self.car.gravity
