"""The static equilibrium of the cars on a rigid, perfect track (``f_static``).

Oracle: a car symmetric front to rear and left to right puts a quarter of the car body's
weight, half a bogie's, a whole wheelset's and half a motor's attraction on each wheelset,
pulls each reaction plate up by the attraction and puts no lateral force nor roll moment on
the track. The creep car has no static lateral stiffness (its wheelsets are held laterally
by the contact only in motion), so its free-DOF stiffness is singular: the equilibrium
is the one orthogonal to the car's free sway and yaw, and must hold for every drawn vehicle
(``limenv.env.randomize``), not only where an LU factorisation of the singular matrix
happens to find no zero pivot.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from limenv.env.randomize import STIFFNESSES, with_payload
from limenv.env.realism import MAX_TOLERANCE
from limenv.vehicle import VehicleConfig
from limenv.vehicle.assembly import assemble
from limenv.vehicle.car import (
    _lim_car_bodies,
    _static_interface_forces,
    sway_and_yaw_modes,
)
from limenv.vehicle.creep_car import build_creep_car

N_WS = 4


def closed_form_static_forces(cfg: VehicleConfig, load: str = "AW2") -> np.ndarray:
    """(16,) the force on the track of the symmetric car: wheelsets (y, roll, z), plates (z,
    roll)."""
    g, f0 = cfg.gravity, cfg.lim.design_force
    axle = (cfg.car_body_mass_for(load) / 4.0 + cfg.bogie_mass / 2.0 + cfg.wheelset_mass) * g
    out = np.zeros(3 * N_WS + 4)
    out[2:3 * N_WS:3] = -(axle + f0 / 2.0)
    out[3 * N_WS::2] = f0
    return out


def drawn_vehicle(rng: np.random.Generator) -> VehicleConfig:
    """A vehicle as the env's randomiser draws it: a payload fraction and each suspension
    stiffness within a tolerance of its own up to the largest accepted one."""
    base = VehicleConfig()
    tolerance = rng.uniform(0.0, MAX_TOLERANCE)
    factors = rng.uniform(1.0 - tolerance, 1.0 + tolerance, len(STIFFNESSES))
    return replace(with_payload(base, float(rng.uniform(0.0, 1.0))),
                   **{name: f * getattr(base, name)
                      for name, f in zip(STIFFNESSES, factors, strict=True)})


def assert_closed_form(cfg: VehicleConfig) -> None:
    car = build_creep_car(cfg)
    expected = closed_form_static_forces(cfg)
    scale = np.abs(expected).max()
    np.testing.assert_allclose(car.f_static, expected, rtol=0.0, atol=1e-12 * scale)


def test_creep_car_static_forces_where_the_singular_solve_failed():
    """The payload fraction 0.36 gave an exactly zero LU pivot ('Singular matrix')."""
    assert_closed_form(with_payload(VehicleConfig(), 0.36))
    assert_closed_form(VehicleConfig())


@pytest.mark.slow
def test_creep_car_static_forces_over_two_thousand_drawn_vehicles():
    rng = np.random.default_rng(20260)
    for _ in range(2_000):
        assert_closed_form(drawn_vehicle(rng))


def test_sway_and_yaw_are_the_creep_cars_motions_without_static_stiffness():
    car = build_creep_car()
    cfg = VehicleConfig()
    body, bogies, _, _ = _lim_car_bodies(cfg, "AW2")
    # the guided wheelsets' (y, yaw) follow the Hertz car's 15 + 4 n_ws DOF
    y_ws = [15 + 4 * N_WS + 2 * l for l in range(N_WS)]
    modes = np.zeros((car.n_free, 2))
    for k, x in [(body.coords, 0.0), *((b.coords, xb) for b, xb in
                                       zip(bogies, cfg.bogie_offsets(), strict=True))]:
        modes[k[0]], modes[k[2], 1] = (1.0, x), 1.0
    for j, x in zip(y_ws, cfg.axle_offsets(), strict=True):
        modes[j], modes[j + 1, 1] = (1.0, x), 1.0
    scale = np.abs(car.K).max()
    # a rigid sway (every body's y = 1) and yaw (y = x psi, yaw = psi) strain no spring
    assert np.abs(car.K @ modes).max() < 1e-12 * scale
    # ... and load the track only through the LIM attraction F0 moved sideways over its
    # plate: a roll moment F0 y_bogie on each plate (gravity on tilted bodies), else nothing
    on_track = car.K_uw.T @ modes
    rolls = [car.iface_names.index(f"plate {m} roll") for m in range(2)]
    others = [k for k in range(car.n_iface) if k not in rolls]
    assert np.abs(on_track[others]).max() < 1e-12 * scale
    F0 = car.static_lim_force
    np.testing.assert_allclose(np.abs(on_track[rolls]),
                               np.column_stack([F0, F0 * np.abs(cfg.bogie_offsets())]),
                               rtol=1e-12)
    flat = build_creep_car(tilt_gravity=False)
    assert np.abs(flat.K_uw.T @ modes).max() < 1e-12 * scale
    # ... and are the only such motions: K is of full rank on their complement
    eig = np.linalg.eigvalsh(car.K)
    assert np.sum(eig < 1e-9 * scale) == 2
    assert eig[2] > 1e4


def test_static_load_doing_work_on_a_free_motion_is_refused():
    """A lateral load on a car with a free sway has no static equilibrium: refused, not
    answered with the projection of the load."""
    cfg = VehicleConfig()
    body, bogies, wheelsets, plates = _lim_car_bodies(cfg, "AW2")
    asm = assemble([body, *bogies, *wheelsets, *plates], [], 15 + 16)
    placed = [(body, 0.0), *zip(bogies, cfg.bogie_offsets(), strict=True)]
    modes = sway_and_yaw_modes(placed, 15)
    load_u = np.zeros(15)
    load_u[body.coords[0]] = 1e3
    with pytest.raises(ValueError, match="no static equilibrium"):
        _static_interface_forces(asm, 15, load_u, np.zeros(16), modes)
