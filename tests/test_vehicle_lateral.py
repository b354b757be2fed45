"""Lateral dynamics on rigid straight track: oracles of docs/CONTACT.md and the issue.

- a free wheelset rolls with Klingel's wavelength 2 pi sqrt(r0 b / lambda_e) (2 %), also at
  a time step that an explicit scheme could not take against the creep damping f/V;
- a rigid two-axle bogie with the bogie formula (3 %): exactly docs/CONTACT.md's for f11 = f22,
  its general form sqrt(1 + f22 d^2 / (f11 b^2)) for Kalker's coefficients;
- the lateral car reuses the project's car matrices (naive twin: the lateral block of
  build_car with the LIM stiffness);
- critical speed: the time integration's growth rate equals the linearised system's
  eigenvalue; the speed scan finds the eigenvalue's critical speed; it lies above 90 km/h;
  the flange limit cycle persists below it (subcritical hunting), still above 90 km/h.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from limenv.cli import main
from limenv.vehicle import VehicleConfig, build_car
from limenv.vehicle.guidance import CreepContact, guidance_model
from limenv.vehicle.lateral import (
    critical_speed_eigen,
    critical_speed_scan,
    decays,
    free_wheelset,
    growth_rate,
    lateral_car,
    limit_cycle_speed,
    max_real_part,
    rigid_bogie,
    simulate,
    wavelength,
)

R0 = 0.365
WHEELSETS_Y = [9, 11, 13, 15]


@pytest.fixture(scope="module")
def contact():
    return CreepContact()


def _klingel(guidance):
    b = guidance.geometry.half_spacing
    lam = guidance.geometry.derivative_at_centre()[0] / 2.0
    return 2.0 * math.pi * math.sqrt(R0 * b / lam), lam, b


@pytest.mark.parametrize(("speed", "dt"), [(2.0, 1e-3), (5.0, 1e-3), (2.0, 2e-2)])
def test_free_wheelset_rolls_with_klingels_wavelength(contact, speed, dt):
    model = free_wheelset()
    guidance = guidance_model(contact, R0, model.wheel_loads)
    L, lam, _ = _klingel(guidance)
    assert lam == pytest.approx(0.0523, abs=5e-4)  # 1:20 cone with the wheelset's roll
    run = simulate(model, guidance, speed, [1e-3, 0.0], duration=4.0 * L / speed, dt=dt)
    assert wavelength(run.distance, run.q[:, 0]) == pytest.approx(L, rel=0.02)


def _bogie_wavelength(model, guidance, speed=3.0):
    L0 = 2.0 * math.pi * math.sqrt(R0 * 0.7465 / 0.05 * (1 + (1.0 / 0.7465) ** 2))
    run = simulate(model, guidance, speed, [1e-3, 0.0], duration=4.0 * L0 / speed)
    return wavelength(run.distance, run.q[:, 0])


def test_rigid_bogie_follows_the_bogie_formula(contact):
    """docs/CONTACT.md's formula holds for pure creep with f11 = f22 (its derivation's
    assumption): here f22 := f11 and no spin coefficients."""
    model = rigid_bogie()
    guidance = guidance_model(contact, R0, model.wheel_loads)
    coef = guidance.coefficients.copy()
    coef[..., 1] = coef[..., 0]
    coef[..., 2:] = 0.0
    guidance = dataclasses.replace(guidance, coefficients=coef)
    _, lam, b = _klingel(guidance)
    d = VehicleConfig().wheelbase_half
    formula = 2.0 * math.pi * math.sqrt((R0 * b / lam) * (1.0 + (d / b) ** 2))
    assert _bogie_wavelength(model, guidance) == pytest.approx(formula, rel=0.03)


def test_rigid_bogie_with_kalkers_coefficients(contact):
    """With f22 < f11 (Kalker) the quasi-static creep balance gives
    2 pi sqrt((r0 b / lambda) (1 + f22 d^2 / (f11 b^2))): shorter than docs/CONTACT.md's."""
    model = rigid_bogie()
    guidance = guidance_model(contact, R0, model.wheel_loads)
    _, lam, b = _klingel(guidance)
    d = VehicleConfig().wheelbase_half
    f11, f22 = guidance.coefficients[0, 0, :2]
    general = 2.0 * math.pi * math.sqrt((R0 * b / lam) * (1.0 + f22 * d * d / (f11 * b * b)))
    measured = _bogie_wavelength(model, guidance)
    assert measured == pytest.approx(general, rel=0.03)
    assert measured < 2.0 * math.pi * math.sqrt((R0 * b / lam) * (1.0 + (d / b) ** 2))


@pytest.mark.parametrize("tilt_gravity", [True, False])
@pytest.mark.parametrize("load", ["AW0", "AW2"])
def test_lateral_car_is_the_lateral_block_of_the_project_car(load, tilt_gravity):
    """Without the longitudinal springs (which only act on the new wheelset yaw and the
    bogies' yaw against them) the body and bogie block equals build_car's lateral block
    (y, roll, yaw of each body) with the linearised LIM attraction, with or without the
    gravitational stiffness of the tilted bodies as the car is built; so does the coupling
    of the bodies to the wheelsets' lateral coordinates (the project car's interface
    columns: its wheelsets follow the track)."""
    cfg = VehicleConfig(primary_longitudinal_stiffness=0.0,
                        secondary_longitudinal_stiffness=0.0)
    lat = lateral_car(cfg, load, tilt_gravity=tilt_gravity)
    ref = build_car(cfg, load, include_lim_stiffness=True, tilt_gravity=tilt_gravity)
    idx = [5 * b + j for b in range(3) for j in range(3)]
    for name in ("M", "C", "K"):
        np.testing.assert_allclose(getattr(lat, name)[:9, :9],
                                   getattr(ref, name)[np.ix_(idx, idx)], rtol=1e-12,
                                   atol=1e-9 * np.abs(getattr(ref, name)).max())
    ws_y = [list(ref.iface_names).index(f"wheelset {l} y") for l in range(4)]
    np.testing.assert_allclose(lat.K[:9, WHEELSETS_Y], ref.K_uw[np.ix_(idx, ws_y)], rtol=1e-12,
                               atol=1e-9 * np.abs(ref.K).max())
    np.testing.assert_allclose(lat.K[np.ix_(WHEELSETS_Y, WHEELSETS_Y)],
                               ref.K_ww[np.ix_(ws_y, ws_y)], rtol=1e-12,
                               atol=1e-9 * np.abs(ref.K).max())
    np.testing.assert_allclose(lat.wheel_loads, ref.static_wheel_loads, rtol=1e-12)


@pytest.mark.parametrize("load", ["AW0", "AW2"])
def test_lateral_car_gravity_stiffness_closed_forms(load):
    """The gravitational stiffness of the tilted bodies against
    limenv.vehicle.car.gravity_stiffness's closed forms (W_c the car-body weight, W_t a
    bogie's, F_0 a motor's attraction): the car-body roll -W_c h1, coupled to each bogie's
    roll by +W_c h1 / 2; the car body pushed laterally by the force -W_c theta_bogie / 2 of
    its weight on each tilted bogie (the stiffness +W_c / 2); a bogie's roll
    +W_c h2 / 2 - (W_c / 2 + W_t + F_0) h3. It is the default."""
    cfg = VehicleConfig()
    with_g, without = lateral_car(cfg, load), lateral_car(cfg, load, tilt_gravity=False)
    Kg = with_g.K - without.K
    g, h1, h2, h3 = cfg.gravity, cfg.h1, cfg.h2, cfg.h3
    Wc, Wt, F0 = cfg.car_body_mass_for(load) * g, cfg.bogie_mass * g, cfg.lim.design_force
    scale = Wc * h1
    expected = {(1, 1): -Wc * h1, (1, 4): Wc * h1 / 2, (1, 7): Wc * h1 / 2,
                (0, 4): Wc / 2, (0, 7): Wc / 2,
                (4, 4): Wc * h2 / 2 - (Wc / 2 + Wt + F0) * h3,
                (7, 7): Wc * h2 / 2 - (Wc / 2 + Wt + F0) * h3}
    for (i, j), val in expected.items():
        assert Kg[i, j] == pytest.approx(val, rel=1e-9, abs=1e-9 * scale), (i, j)
        assert Kg[j, i] == pytest.approx(val, rel=1e-9, abs=1e-9 * scale), (j, i)
    with pytest.raises(TypeError, match="tilt_gravity"):
        lateral_car(cfg, load, tilt_gravity=1)


def test_lateral_car_translates_freely_without_its_contacts():
    model = lateral_car()
    shift = np.zeros(model.n)
    shift[[0, 3, 6, *WHEELSETS_Y]] = 1.0
    assert np.abs(model.K @ shift).max() < 1e-6 * np.abs(model.K).max()
    for name in ("M", "C", "K"):
        m = getattr(model, name)
        np.testing.assert_allclose(m, m.T, atol=1e-9 * np.abs(m).max())


@pytest.fixture(scope="module")
def car_aw2(contact):
    model = lateral_car(load="AW2")
    return model, guidance_model(contact, R0, model.wheel_loads)


def test_time_integration_grows_at_the_eigenvalue_rate(car_aw2):
    model, guidance = car_aw2
    q0 = np.zeros(model.n)
    q0[WHEELSETS_Y] = 1e-6
    for kmh in (270.0, 285.0):
        run = simulate(model, guidance, kmh / 3.6, q0, duration=30.0)
        assert growth_rate(run, WHEELSETS_Y) == pytest.approx(
            max_real_part(model, guidance, kmh / 3.6), abs=2e-3)


def test_speed_scan_finds_the_eigenvalue_critical_speed(car_aw2):
    model, guidance = car_aw2
    v_eig = critical_speed_eigen(model, guidance, np.arange(100.0, 400.0, 20.0) / 3.6)
    q0 = np.zeros(model.n)
    q0[WHEELSETS_Y] = 2e-3
    v_scan = critical_speed_scan(model, guidance, np.array([150.0, 250.0, 350.0]) / 3.6, q0,
                                 30.0, WHEELSETS_Y, tol_speed=1.0 / 3.6)
    assert v_scan == pytest.approx(v_eig, abs=1.0 / 3.6)
    # above it the disturbance grows into flange contact (a limit cycle), below it decays
    run = simulate(model, guidance, v_eig * 1.08, q0, duration=30.0)
    assert not decays(run, WHEELSETS_Y)
    assert np.abs(run.q[:, WHEELSETS_Y]).max() > guidance.flangeway_clearance
    assert decays(simulate(model, guidance, v_eig * 0.92, q0, duration=30.0), WHEELSETS_Y)


@pytest.mark.parametrize("load", ["AW0", "AW2"])
def test_critical_speed_lies_above_the_papers_range(contact, load):
    model = lateral_car(load=load)
    guidance = guidance_model(contact, R0, model.wheel_loads)
    v_eig = critical_speed_eigen(model, guidance, np.arange(40.0, 400.0, 20.0) / 3.6)
    assert v_eig * 3.6 > 90.0
    for kmh in (50.0, 70.0, 90.0):  # the paper's speeds: every mode damped
        assert max_real_part(model, guidance, kmh / 3.6) < 0.0


def test_simulate_refuses_bad_input(car_aw2):
    model, guidance = car_aw2
    with pytest.raises(ValueError, match="q0"):
        simulate(model, guidance, 20.0, np.zeros(3), 1.0)
    with pytest.raises(ValueError, match="speed"):
        simulate(model, guidance, 0.0, np.zeros(model.n), 1.0)
    single = guidance_model(CreepContact(), R0, model.wheel_loads[:1])
    with pytest.raises(ValueError, match="wheelsets"):
        simulate(model, single, 20.0, np.zeros(model.n), 1.0)


def test_flange_limit_cycle_persists_below_the_linear_critical_speed(car_aw2):
    model, guidance = car_aw2
    v_eig = critical_speed_eigen(model, guidance, np.arange(100.0, 400.0, 20.0) / 3.6)
    v_nl = limit_cycle_speed(model, guidance, 1.1 * v_eig, WHEELSETS_Y, tol_speed=2.0 / 3.6)
    assert 90.0 / 3.6 < v_nl < v_eig
    # below it even a disturbance as large as the flangeway clearance dies out
    q0 = np.zeros(model.n)
    q0[WHEELSETS_Y] = guidance.flangeway_clearance
    assert decays(simulate(model, guidance, v_nl - 3.0 / 3.6, q0, 30.0), WHEELSETS_Y)


def test_hunting_command(capsys):
    assert main(["hunting", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    model = lateral_car(load="AW2")
    guidance = guidance_model(CreepContact(), R0, model.wheel_loads)
    assert out["critical_speed_m_s"]["saturated_tangent"] == pytest.approx(
        critical_speed_eigen(model, guidance, np.arange(20.0, 501.0, 10.0) / 3.6), rel=1e-9)
    assert out["equivalent_conicity"] == pytest.approx(0.0523, abs=5e-4)
    assert main(["hunting", "--load", "AW0"]) == 0
    assert "critical speed" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["hunting", "--profile", "lm"])
    assert main(["hunting", "--friction", "2"]) == 2
