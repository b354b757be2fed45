"""Vehicle parameters drawn per episode, for robustness studies (domain randomisation).

At every reset, after the speed, the load case and the irregularity (so a seed gives the
same track and speed with and without randomisation), from the environment's
``np_random``, in this order:

- ``payload_range = (lo, hi)``: the payload fraction ``p ~ U(lo, hi)``, car-body mass
  ``M0 + p (M2 - M0)`` between the tare (AW0) and crush (AW2) masses of the vehicle, the
  car-body inertias scaled with it (as ``VehicleConfig.car_body_inertia_for`` scales them
  between load cases); the passage runs as load case 'AW2' with that mass
  (``axle_load_crush`` follows the drawn mass, AW0 stays the vehicle's tare);
- ``stiffness_tolerance = t``: each of the primary and secondary, vertical and lateral
  spring stiffnesses times its own factor ``U(1 - t, 1 + t)``;
- ``damping_tolerance = t``: each of the four damping coefficients likewise.

A tolerance draws one factor per parameter: every spring (damper) of a kind keeps the
same value, so the car stays symmetric (the solver's sparse car matrices assume it; a
draw that would break their pattern raises RuntimeError,
``limenv.sim.SolverHandle.set_vehicle_parameters``). Every car of the train shares
the draw. Suspension components are accepted against a tolerance on the stiffness or on
the damping force at a reference velocity that the component's specification states:
EN 13913:2003 (elastomer-based mechanical parts, e.g. primary rubber springs; its
informative Annex C recommends tolerances), EN 13298:2003 (helical steel suspension
springs), EN 13597:2003 (rubber diaphragms of air springs, the usual secondary spring of
a metro car) and EN 13802:2013 (hydraulic dampers: primary and secondary vertical,
secondary lateral). These standards leave the band to the specification; +-10 % on the
stiffness and the damping is an assumed band for a robustness study
(``stiffness_tolerance=0.1, damping_tolerance=0.1``), not a figure quoted from them. The
episode's vehicle is ``env.unwrapped.scenario.vehicle``.

Cost: each reset assembles and condenses the drawn car (a few milliseconds; measured in
``benchmarks/``), once more when the speed or the load case changes as well.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

STIFFNESSES = ("primary_vertical_stiffness", "primary_lateral_stiffness",
               "secondary_vertical_stiffness", "secondary_lateral_stiffness")
DAMPINGS = ("primary_vertical_damping", "primary_lateral_damping",
            "secondary_vertical_damping", "secondary_lateral_damping")


def with_payload(vehicle, fraction: float):
    """``vehicle`` whose crush-load (AW2) car body carries ``fraction`` of the crush
    payload (0: the tare mass, 1: the vehicle's crush mass), inertias scaled with it."""
    full = vehicle.car_body_mass
    tare = vehicle.car_body_mass_for("AW0")
    mass = tare + fraction * (full - tare)
    r = mass / full
    return replace(vehicle, car_body_mass=mass,
                   car_body_roll_inertia=r * vehicle.car_body_roll_inertia,
                   car_body_pitch_inertia=r * vehicle.car_body_pitch_inertia,
                   car_body_yaw_inertia=r * vehicle.car_body_yaw_inertia,
                   axle_load_crush=vehicle.axle_load_tare
                   + (mass - tare) * vehicle.gravity / 4.0)


class VehicleRandomizer:
    """Per-episode vehicle parameters of an ``EnvConfig``."""

    def __init__(self, cfg):
        self.payload_range = cfg.payload_range
        self.stiffness_tolerance = float(cfg.stiffness_tolerance)
        self.damping_tolerance = float(cfg.damping_tolerance)

    @property
    def active(self) -> bool:
        return (self.payload_range is not None or self.stiffness_tolerance > 0.0
                or self.damping_tolerance > 0.0)

    def draw(self, vehicle, rng: np.random.Generator):
        """A vehicle drawn around ``vehicle`` (the order of the module docstring)."""
        if self.payload_range is not None:
            vehicle = with_payload(vehicle, float(rng.uniform(*self.payload_range)))
        changes = {}
        for names, tol in ((STIFFNESSES, self.stiffness_tolerance),
                           (DAMPINGS, self.damping_tolerance)):
            if tol > 0.0:
                factors = rng.uniform(1.0 - tol, 1.0 + tol, len(names))
                changes.update({n: f * getattr(vehicle, n)
                                for n, f in zip(names, factors, strict=True)})
        return replace(vehicle, **changes) if changes else vehicle

    def check_load(self, cases: tuple[str, ...], name: str) -> None:
        """With a payload range the episode's load case is the crush case with the drawn
        mass: refuse load cases ``cases`` (of argument ``name``) that say otherwise."""
        if self.payload_range is not None and cases != ("AW2",):
            raise ValueError(f"payload_range draws the car-body mass between the tare "
                             f"(AW0) and crush (AW2) masses itself: {name} must be 'AW2', "
                             f"got {cases!r}")

    def apply(self, solver, b: int, scenario, rng: np.random.Generator) -> None:
        """Passage ``b`` of ``solver`` (a ``limenv.sim.SolverHandle``, just reset with
        ``scenario``, the episode's nominal one) takes a vehicle drawn around
        ``scenario.vehicle``."""
        solver.set_vehicle_parameters(
            b, replace(scenario, vehicle=self.draw(scenario.vehicle, rng)))
