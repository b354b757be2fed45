"""LIM car assembly: closed-form frequencies, symmetry, rigid-body invariants, static loads."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg

from limenv.vehicle import (
    TrainConfig,
    VehicleConfig,
    build_car,
    rigid_track_modes,
    split_wheel_loads,
    sprung_mass_car,
)

# paper Table 1 (SI)
MC, JCX, JCY = 33.45e3, 35.0e3, 150.0e3
MT, JTY = 2.85e3, 0.6e3
MW = 1.15e3
K1V, K2V, K2H = 2000e3, 300e3, 250e3
S, D, B2, H1 = 5.57, 1.0, 0.78, 0.64
F0 = 31.96e3
G = 9.81


def dominant_frequency(model, dof: str, include=None) -> float:
    """Frequency [rad/s] of the mode with the largest kinetic-energy share in one DOF."""
    lam, phi = scipy.linalg.eigh(model.K, model.M)
    share = phi**2 * np.diag(model.M)[:, None]
    share /= share.sum(axis=0)
    return math.sqrt(lam[np.argmax(share[model.dof_names.index(dof)])])


def two_dof_omegas(k11, k12, k22, m1, m2) -> np.ndarray:
    """Both natural frequencies of [[k11, k12], [k12, k22]] on diag(m1, m2) (quadratic formula)."""
    tr = k11 / m1 + k22 / m2
    det = (k11 * k22 - k12**2) / (m1 * m2)
    disc = math.sqrt(tr**2 / 4 - det)
    return np.sqrt([tr / 2 - disc, tr / 2 + disc])


STIFF_PRIMARY = dataclasses.replace(VehicleConfig(), primary_vertical_stiffness=K1V * 1e4,
                                    primary_lateral_stiffness=14000e3 * 1e4)
HEAVY_BODY = dataclasses.replace(VehicleConfig(), car_body_mass=MC * 1e4,
                                 car_body_roll_inertia=JCX * 1e4,
                                 car_body_pitch_inertia=JCY * 1e4,
                                 car_body_yaw_inertia=145e3 * 1e4)


def test_car_body_bounce_and_pitch_on_secondary_stage():
    car = build_car(STIFF_PRIMARY)
    assert dominant_frequency(car, "car body z") == pytest.approx(math.sqrt(4 * K2V / MC), rel=0.01)
    assert dominant_frequency(car, "car body pitch") == pytest.approx(
        math.sqrt((4 * K2V * S**2 - MC * 9.81 * H1) / JCY), rel=0.01)  # -W h1: gravity


def test_car_body_lateral_roll_on_secondary_stage():
    car = build_car(STIFF_PRIMARY)
    # lateral springs h1 below the CG: elongation y + h1 roll; roll also from k2v at +-b, and
    # -W h1 from the weight carried on the springs h1 below the CG (gravity_stiffness)
    lower, upper = two_dof_omegas(4 * K2H, 4 * K2H * H1,
                                  4 * K2H * H1**2 + 4 * K2V * B2**2 - MC * 9.81 * H1, MC, JCX)
    lam, phi = scipy.linalg.eigh(car.K, car.M)
    share = phi**2 * np.diag(car.M)[:, None]
    share /= share.sum(axis=0)
    sway = share[car.dof_names.index("car body y")] + share[car.dof_names.index("car body roll")]
    # gravity's -W h1 lowers the sway so far that the lower mode holds the larger roll share:
    # the two modes made of car-body lateral and roll motion, whichever dominates each
    np.testing.assert_allclose(np.sqrt(lam[sway > 0.5]), [lower, upper], rtol=0.01)


def test_bogie_bounce_and_pitch_on_primary_stage():
    car = build_car(HEAVY_BODY)
    # 4 primary vertical springs (2 wheelsets x 2 sides) + 2 secondary on a fixed car body
    omega_bounce = math.sqrt((4 * K1V + 2 * K2V) / MT)
    assert dominant_frequency(car, "front bogie z") == pytest.approx(omega_bounce, rel=0.01)
    assert dominant_frequency(car, "rear bogie z") == pytest.approx(omega_bounce, rel=0.01)
    # the secondary acts at the bogie centre: pitch sees only 4 k1v d^2 (exact, default car,
    # without gravity's terms)
    omega_pitch = math.sqrt(4 * K1V * D**2 / JTY)
    assert dominant_frequency(build_car(tilt_gravity=False), "front bogie pitch") == pytest.approx(
        omega_pitch, rel=1e-9)
    # with them: + W_c/2 h2 (the car-body load lowered by the pitch) - (W_c/2 + W_t + F0) h3
    # (the bogie on the primary springs h3 below its CG); the coupling to the car body's
    # pitch (W_c/2 h1) shifts it by less than 1e-4
    p2, p1 = MC * G / 2, MC * G / 2 + MT * G + F0
    omega_g = math.sqrt((4 * K1V * D**2 + p2 * 0.46 - p1 * 0.085) / JTY)
    assert dominant_frequency(build_car(), "front bogie pitch") == pytest.approx(omega_g, rel=1e-4)


def test_symmetric_bounce_subsystem_exact():
    # body z with both bogies in phase: 4 k2v between them, 8 k1v to the fixed wheelsets
    expected = two_dof_omegas(4 * K2V, -4 * K2V, 4 * K2V + 8 * K1V, MC, 2 * MT)
    lam = np.sqrt(scipy.linalg.eigh(build_car().K, build_car().M, eigvals_only=True))
    for omega in expected:
        assert np.min(np.abs(lam - omega)) < 1e-9 * omega


def test_lim_stiffness_softens_bogie_bounce():
    car = build_car(HEAVY_BODY, include_lim_stiffness=True)
    dfdgap = F0 * (2 * 0.3408 * 10 - 9.5308) / 88.792 * 1e3  # paper Eq. 1, [N/m] (< 0)
    omega = math.sqrt((4 * K1V + 2 * K2V + dfdgap) / MT)
    assert dominant_frequency(car, "front bogie z") == pytest.approx(omega, rel=0.01)
    assert car.includes_lim_stiffness and not build_car().includes_lim_stiffness


@pytest.mark.parametrize("load", ["AW0", "AW2"])
@pytest.mark.parametrize("lim", [False, True])
def test_matrices_symmetric_and_definite(load, lim):
    car = build_car(load=load, include_lim_stiffness=lim)
    for name in ("M", "C", "K", "K_ww", "C_ww", "M_ww"):
        a = getattr(car, name)
        np.testing.assert_allclose(a, a.T, rtol=0, atol=1e-9 * np.abs(a).max(), err_msg=name)
    assert np.all(np.linalg.eigvalsh(car.M) > 0)
    assert np.all(np.linalg.eigvalsh(car.C) > 0)
    if not lim:
        assert np.all(np.linalg.eigvalsh(car.K) > 0)
    assert car.K.shape == (15, 15) and car.K_uw.shape == (15, 16)


def _rigid_motions(cfg: VehicleConfig) -> dict[str, np.ndarray]:
    """Whole-car rigid motions over [u; w] (about the car-body CG)."""
    h12, h123 = cfg.h1 + cfg.h2, cfg.h1 + cfg.h2 + cfg.h3
    xb, xw = cfg.bogie_offsets(), cfg.axle_offsets()
    out = {}
    for name in ("y", "z", "roll", "pitch", "yaw"):
        t = np.zeros(31)
        for b in range(3):
            x = 0.0 if b == 0 else xb[b - 1]
            zc = 0.0 if b == 0 else -h12
            y, roll, yaw, z, pitch = 5 * b, 5 * b + 1, 5 * b + 2, 5 * b + 3, 5 * b + 4
            if name == "y":
                t[y] = 1.0
            elif name == "z":
                t[z] = 1.0
            elif name == "roll":
                t[roll], t[y] = 1.0, -zc
            elif name == "pitch":
                t[pitch], t[z] = 1.0, -x
            else:
                t[yaw], t[y] = 1.0, x
        for l in range(4):
            y, roll, z = 15 + 3 * l, 16 + 3 * l, 17 + 3 * l
            if name == "y":
                t[y] = 1.0
            elif name == "z":
                t[z] = 1.0
            elif name == "roll":
                t[roll], t[y] = 1.0, h123
            elif name == "pitch":
                t[z] = -xw[l]
            else:
                t[y] = xw[l]
        for m in range(2):
            z, roll = 27 + 2 * m, 28 + 2 * m
            t[z] = {"z": 1.0, "pitch": -xb[m]}.get(name, 0.0)
            t[roll] = 1.0 if name == "roll" else 0.0
        out[name] = t
    return out


def test_rigid_motions_strain_no_spring():
    cfg = VehicleConfig()
    car = build_car(cfg, tilt_gravity=False)  # the springs alone (gravity: below)
    K_all = np.block([[car.K, car.K_uw], [car.K_uw.T, car.K_ww]])
    C_all = np.block([[car.C, car.C_uw], [car.C_uw.T, car.C_ww]])
    for name, t in _rigid_motions(cfg).items():
        assert np.abs(K_all @ t).max() < 1e-9 * np.abs(K_all).max(), name
        assert np.abs(C_all @ t).max() < 1e-9 * np.abs(C_all).max(), name
        # actuators are internal forces: no work on a rigid motion
        assert np.abs(car.actuator_B.T @ t[:15]).max() < 1e-12, name
    lim_car = build_car(cfg, include_lim_stiffness=True, tilt_gravity=False)
    K_lim = np.block([[lim_car.K, lim_car.K_uw], [lim_car.K_uw.T, lim_car.K_ww]])
    for name in ("y", "z", "roll", "yaw"):  # plates follow these, not the pitch
        assert np.abs(K_lim @ _rigid_motions(cfg)[name]).max() < 1e-9 * np.abs(K_lim).max()
    # gravity's potential is linear in the CG displacements: its stiffness does no work on a
    # rigid vertical translation (it does on rotations: the loads' lateral components)
    grav = build_car(cfg)
    K_g = np.block([[grav.K, grav.K_uw], [grav.K_uw.T, grav.K_ww]]) - K_all
    assert np.abs(K_g).max() > 1e3
    assert np.abs(K_g @ _rigid_motions(cfg)["z"]).max() < 1e-9 * np.abs(K_g).max()


def test_primary_coupling_pattern():
    car = build_car(tilt_gravity=False)
    # bogie 0 bounce vs wheelset 0 vertical: 2 springs k1v; bogie pitch: -d * (-k1v) * 2
    assert car.K_uw[8, 2] == pytest.approx(-2 * K1V)
    assert car.K_uw[9, 2] == pytest.approx(2 * K1V * D)
    assert car.K_uw[9, 5] == pytest.approx(-2 * K1V * D)
    assert np.all(car.K_uw[:, 12:] == 0.0)  # plates: no springs without the LIM term
    np.testing.assert_allclose(np.diag(car.M_ww), [MW, 1.12e3, MW] * 4 + [0.0] * 4)
    # with gravity the plates couple through the attraction F0 along the plate's normal: a
    # rolled plate pulls its bogie sideways by F0 theta (lim_attraction), nothing else
    plates = build_car().K_uw[:, 12:]
    want = np.zeros_like(plates)
    want[5, 1] = want[10, 3] = -F0  # front / rear bogie y against plate 0 / 1 roll
    np.testing.assert_allclose(plates, want, atol=1e-6)


def test_actuator_map():
    car = build_car()
    Bm = car.actuator_B
    assert Bm.shape == (15, 6) and car.actuator_names[0] == "front bogie left vertical"
    # front left vertical: car body up at (s, b, -h1), front bogie down at (0, b, h2)
    np.testing.assert_allclose(Bm[:, 0][[3, 1, 4, 8, 6]], [1.0, B2, -S, -1.0, -B2])
    # rear lateral: car body to +y at x = -s, h1 below the CG; bogie to -y, h2 above its CG
    np.testing.assert_allclose(Bm[:, 5][[0, 1, 2, 10, 11]], [1.0, H1, -S, -1.0, 0.46])


@pytest.mark.parametrize("load", ["AW0", "AW2"])
def test_static_equilibrium(load):
    cfg = VehicleConfig()
    car = build_car(cfg, load)
    mc = cfg.car_body_mass_for(load)
    weight = car.mass * G
    # spec: wheelset vertical = -(m_w + (M_c/2 + M_t)/2) g - F0/2, plate = +F0
    np.testing.assert_allclose(car.f_static[[2, 5, 8, 11]], -(MW + (mc / 2 + MT) / 2) * G - F0 / 2,
                               rtol=1e-12)
    np.testing.assert_allclose(car.f_static[[12, 14]], F0, rtol=1e-12)
    np.testing.assert_allclose(car.f_static[[0, 1, 3, 4, 6, 7, 9, 10, 13, 15]], 0.0, atol=1e-6)
    assert car.static_wheel_loads.sum() == pytest.approx(weight + 2 * F0, rel=1e-12)
    assert car.static_wheel_loads_without_lim.sum() == pytest.approx(weight, rel=1e-12)
    assert -car.f_static.sum() == pytest.approx(weight, rel=1e-12)  # deck gets the weight
    train = TrainConfig(car=cfg)
    assert train.n_cars * car.static_wheel_loads.sum() == pytest.approx(
        train.weight(load) + 2 * train.n_cars * F0, rel=1e-12)


def test_load_cases_against_paper():
    cfg = VehicleConfig()
    # M_c(AW0) = 33.45 t - 4 (109.38 - 74.95) kN / g (docs/MODEL.md)
    assert cfg.car_body_mass_for("AW0") == pytest.approx(MC - 4 * 34.43e3 / G, rel=1e-12)
    np.testing.assert_allclose(cfg.car_body_inertia_for("AW0"),
                               np.array([35e3, 150e3, 145e3]) * cfg.car_body_mass_for("AW0") / MC)
    aw0, aw2 = build_car(cfg, "AW0"), build_car(cfg, "AW2")
    tare = aw0.static_wheel_loads_without_lim.sum(axis=1)
    crush = aw2.static_wheel_loads_without_lim.sum(axis=1)
    np.testing.assert_allclose(crush - tare, 109.38e3 - 74.95e3, rtol=1e-12)
    # the paper's axle loads are the Table 1 masses at g = 10 m/s^2; at 9.81 they are 1.9 % lower
    np.testing.assert_allclose(crush, 109.38e3 * 0.981, rtol=1e-3)
    g10 = dataclasses.replace(cfg, gravity=10.0)
    np.testing.assert_allclose(build_car(g10, "AW2").static_wheel_loads_without_lim.sum(axis=1),
                               109.38e3, rtol=1e-4)
    np.testing.assert_allclose(build_car(g10, "AW0").static_wheel_loads_without_lim.sum(axis=1),
                               74.95e3, rtol=1e-4)
    # the attraction adds F0 per bogie, half per axle
    np.testing.assert_allclose(aw0.static_axle_loads - tare, F0 / 2, rtol=1e-12)


def test_interface_metadata():
    car = build_car()
    assert car.n_free == 15 and car.n_iface == 16
    np.testing.assert_array_equal(car.motor_dofs, [[8, 6, 9], [13, 11, 14]])
    np.testing.assert_array_equal(car.motor_iface, [[12, 13], [14, 15]])
    np.testing.assert_array_equal(car.wheelset_iface[1], [3, 4, 5])
    np.testing.assert_array_equal(car.iface_component, [0, 1, 2] * 4 + [2, 1, 2, 1])
    np.testing.assert_allclose(car.iface_offset[[0, 3, 6, 9, 12, 14]],
                               [S + D, S - D, -S + D, -S - D, S, -S])
    assert car.iface_irregular.sum() == 12 and not car.iface_irregular[12:].any()
    assert car.dof_names[:5] == ("car body y", "car body roll", "car body yaw", "car body z",
                                 "car body pitch")
    assert car.contact_half_spacing == 0.7465  # b0: (1435 mm + railhead) / 2, docs/CONTACT.md


def test_split_wheel_loads():
    # 100 kN axle, right wheel 10 kN heavier: moment on the track B (P_R - P_L)
    pl, pr = split_wheel_loads(-100e3, 0.7175 * 10e3, 0.7175)
    assert (pl, pr) == pytest.approx((45e3, 55e3))


def test_train_layout():
    train = TrainConfig()
    axles = train.axle_positions(100.0)
    assert axles.shape == (4, 4)
    assert axles[0, 0] == pytest.approx(100.0 - 18.37 / 2 + S + D)
    # between cars: last axle to next first axle = L - 2 (s + d)
    assert axles[0, 3] - axles[1, 0] == pytest.approx(18.37 - 2 * (S + D))
    np.testing.assert_allclose(np.diff(train.car_centres(0.0)), -18.37)
    np.testing.assert_allclose(train.motor_positions(0.0), train.bogie_positions(0.0))
    np.testing.assert_allclose(train.bogie_positions(0.0)[:, 0] - train.bogie_positions(0.0)[:, 1],
                               2 * S)
    assert train.length == pytest.approx(4 * 18.37) and train.car_spacing == 18.37


def test_sprung_mass_car():
    car = sprung_mass_car(5750.0, 1595e3)
    np.testing.assert_allclose([car.M[0, 0], car.K[0, 0], car.K_uw[0, 0], car.K_ww[0, 0]],
                               [5750.0, 1595e3, -1595e3, 1595e3])
    assert car.M_ww[0, 0] == 0.0 and car.f_static[0] == pytest.approx(-5750.0 * 9.81)
    assert rigid_track_modes(car).frequencies_hz[0] == pytest.approx(
        math.sqrt(1595e3 / 5750.0) / (2 * math.pi))
    assert car.motor_dofs.shape == (0, 3) and car.actuator_B.shape == (1, 0)


def test_mode_labels():
    modes = rigid_track_modes(build_car())
    assert modes.labels[1] == "car body bounce"
    assert modes.labels[0].startswith("car body lateral")
    assert "bogies bounce (in phase)" in modes.labels
    assert np.all(np.diff(modes.frequencies_hz) >= 0)


@pytest.mark.parametrize("kwargs, name", [
    ({"bogie_mass": -1.0}, "bogie_mass"), ({"h1": -0.1}, "h1"),
    ({"wheelbase_half": 6.0}, "wheelbase_half"), ({"gravity": 0.0}, "gravity"),
    ({"axle_load_tare": 120e3}, "axle_load_tare"),
    ({"secondary_vertical_damping": math.nan}, "secondary_vertical_damping"),
])
def test_bad_vehicle_config_names_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        VehicleConfig(**kwargs)


def test_bad_inputs_name_parameter():
    with pytest.raises(ValueError, match="load"):
        build_car(load="AW3")
    with pytest.raises(ValueError, match="n_cars"):
        TrainConfig(n_cars=0)
    with pytest.raises(ValueError, match="stiffness"):
        sprung_mass_car(1.0, -2.0)
    with pytest.raises(ValueError, match="x_front"):
        TrainConfig().axle_positions(math.nan)
