"""Gravity on tilted bodies: the geometric stiffness of the preloaded suspension
(limenv.vehicle.assembly.preload_stiffness, limenv.vehicle.car.gravity_stiffness)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation

from limenv.sim import Scenario, Simulator
from limenv.track import MeasuredProfile, write_profile_csv
from limenv.vehicle import build_car
from limenv.vehicle.assembly import RigidBody, SpringDamper, preload_stiffness
from limenv.vehicle.config import VehicleConfig

CROSS_LEVEL = 0.010  # [m], left rail up
SPEED = 10.0  # [km/h]


def test_preload_stiffness_is_the_hessian_of_the_exact_elongation():
    """Naive twin: the exact elongation n . R_b^T (x_a - x_b) of finite rotations (scipy,
    rotation vectors) differentiated twice by central differences."""
    rng = np.random.default_rng(5)
    a = RigidBody("a", 1.0, (1.0, 1.0, 1.0), (0, 1, 2, 3, 4))
    b = RigidBody("b", 1.0, (1.0, 1.0, 1.0), (5, 6, 7, 8, 9))
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    pa, pb = rng.normal(size=3), rng.normal(size=3)
    spring = SpringDamper("s", a, tuple(pa), b, tuple(pb), tuple(n), 1.0, 0.0)
    K = preload_stiffness([spring], [1.0], 10)

    def elongation(q):
        def place(body):
            iy, iroll, iyaw, iz, ipitch = body.coords
            R = Rotation.from_rotvec([q[iroll], q[ipitch], q[iyaw]]).as_matrix()
            return R, np.array([0.0, q[iy], q[iz]])
        Ra, ca = place(a)
        Rb, cb = place(b)
        # static state: the attachment points coincide, CG of a at pb - pa from b's
        xa = (pb - pa) + ca + Ra @ pa
        xb = cb + Rb @ pb
        return n @ (Rb.T @ (xa - xb))

    h = 1e-4
    H = np.zeros((10, 10))
    for i in range(10):
        for j in range(10):
            e = np.zeros((4, 10))
            for r, (si, sj) in enumerate(((h, h), (h, -h), (-h, h), (-h, -h))):
                e[r, i] += si
                e[r, j] += sj
            f = [elongation(x) for x in e]
            H[i, j] = (f[0] - f[1] - f[2] + f[3]) / (4 * h * h)
    np.testing.assert_allclose(K, H, atol=1e-5)


def _sway(K, M):
    lam = scipy.linalg.eigh(K, M, eigvals_only=True)
    return np.sqrt(lam) / (2 * np.pi)


@pytest.mark.parametrize("load", ["AW2", "AW0"])
def test_car_body_sway_mode_with_gravity_matches_the_two_dof_estimate(load):
    """Car body on the secondary springs, bogies fixed: lateral y and roll phi with
    m y'' + k_y (y + h1 phi) = 0, J phi'' + k_y h1 (y + h1 phi) + (k_phi - W h1) phi = 0
    (k_y = 4 k2h, k_phi = 4 k2v b^2, the -W h1 of the weight carried on springs below the
    CG). The car's lower sway mode with the bogies fixed is within 2 % of it."""
    cfg = VehicleConfig()
    car = build_car(cfg, load)
    m = cfg.car_body_mass_for(load)
    J = cfg.car_body_inertia_for(load)[0]
    h1, b = cfg.h1, cfg.secondary_half_spacing
    ky = 4 * cfg.secondary_lateral_stiffness
    kphi = 4 * cfg.secondary_vertical_stiffness * b * b
    W = m * cfg.gravity
    K2 = np.array([[ky, ky * h1], [ky * h1, ky * h1 * h1 + kphi - W * h1]])
    f_ref = _sway(K2, np.diag([m, J]))[0]
    body = slice(0, 5)  # the car body's (y, roll, yaw, z, pitch)
    f_car = _sway(car.K[body, body], car.M[body, body])
    lower = f_car[np.argmin(abs(f_car - f_ref))]
    assert lower == pytest.approx(f_ref, rel=0.02)


def _closed_form_roll_moment(cfg: VehicleConfig, load: str, theta: float) -> float:
    """Quasi-static roll equilibrium of the car on a track rolled by theta, in the track's
    frame (wheelsets and plates fixed in it, gravity with the lateral component -m g theta
    on every body). Per bogie and half car body, q = (y_c, phi_c, y_t, phi_t):

        V = 1/2 K2y s2^2 + 1/2 K2phi (phi_c - phi_t)^2 + 1/2 K1y s1^2 + 1/2 K1phi phi_t^2
            + P2 [-h1 phi_c^2 / 2 + h2 phi_t^2 / 2 + h1 phi_c phi_t + phi_t (y_c - y_t)]
            - P1 h3 phi_t^2 / 2 + (W_c / 2) theta y_c + W_t theta y_t,

    s2 = y_c + h1 phi_c - y_t + h2 phi_t, s1 = y_t + h3 phi_t, P2 = W_c / 2 the secondary
    load (turning with the bogie), P1 = W_c / 2 + W_t + F_0 the primary load (with the LIM
    attraction F_0); K2y = 2 k2h, K2phi = 2 k2v b^2, K1y = 4 k1h, K1phi = 4 k1v a^2.
    Moment balance about the axle line (where the wheel loads are split): the weights at
    their heights H_i above the axles and displaced positions y_i, and the attraction at
    the bogies, M = sum m_i g (theta H_i - y_i) - F_0 y_t (the LIM's roll moment, about
    0.5 % here, left out)."""
    g = cfg.gravity
    Wc, Wt, F0 = cfg.car_body_mass_for(load) * g, cfg.bogie_mass * g, cfg.lim.design_force
    h1, h2, h3 = cfg.h1, cfg.h2, cfg.h3
    b, a = cfg.secondary_half_spacing, cfg.primary_half_spacing
    K2y, K2phi = 2 * cfg.secondary_lateral_stiffness, 2 * cfg.secondary_vertical_stiffness * b * b
    K1y, K1phi = 4 * cfg.primary_lateral_stiffness, 4 * cfg.primary_vertical_stiffness * a * a
    P2, P1 = Wc / 2, Wc / 2 + Wt + F0
    s2, s1 = np.array([1, h1, -1, h2]), np.array([0, 0, 1, h3])
    rel, phit = np.array([0, 1, 0, -1]), np.array([0, 0, 0, 1])
    K = (K2y * np.outer(s2, s2) + K2phi * np.outer(rel, rel) + K1y * np.outer(s1, s1)
         + K1phi * np.outer(phit, phit))
    K[1, 1] -= P2 * h1
    K[3, 3] += P2 * h2 - P1 * h3
    K[1, 3] += P2 * h1
    K[3, 1] += P2 * h1
    K[0, 3] += P2
    K[3, 0] += P2
    K[2, 3] -= P2
    K[3, 2] -= P2
    yc, _, yt, _ = np.linalg.solve(K, -np.array([Wc / 2 * theta, 0.0, Wt * theta, 0.0]))
    return 2 * ((Wc / 2) * (theta * (h1 + h2 + h3) - yc) + Wt * (theta * h3 - yt) - F0 * yt)


def _cross_level_balance(sim, theta: float, P: np.ndarray) -> float:
    """The exact static roll balance of the car on a track rolled by theta, in fixed axes,
    about the line of the lateral wheel-rail forces (the axle on the rigid-track contacts,
    the rail head on creep: r0 below the axle), from the car's final state; the suspension,
    its preloads and the LIM are internal. The external moments: each weight -m g at its
    CG's lateral displacement y (the DOF; the wheelsets' where they have one), -m g y; the
    rail reactions of wheelset l, the loads P_L, P_R normal to the rail plane at its contact
    points, B (P_L - P_R) + (P_L + P_R) y_l; the track holding plate m against the
    attraction F_m and the LIM roll moment M_m. The attraction's preload acts between the
    bogie's and the plate's points at the bogie's CG (limenv.vehicle.car.lim_attraction),
    normal to the plate rolled by theta: on the plate the vertical -F_m at the bogie's
    y_m (the preload's moment F_m (y_bogie - y_plate)) and the lateral F_m theta at the
    height H_m of the bogie's CG above the line, taken by the track since the plate has no
    lateral coordinate: -(F_m (y_m + theta H_m) + M_m). So

        B sum_l (P_R - P_L) = -g sum_i m_i y_i + sum_l P_l y_l - sum_m (F_m (y_m + theta H_m)
                                                                       + M_m).
    """
    cfg, car = sim.scenario.vehicle, sim.batch.car
    names = list(car.dof_names)
    u = sim.batch.state.u[0, 0]
    lim = sim.batch.state.lim_w[0, 0]

    def y(body: str) -> float:
        return float(u[names.index(f"{body} y")]) if f"{body} y" in names else 0.0

    bogies = [y(f"{n} bogie") for n in ("front", "rear")]
    axles = [y(f"wheelset {l}") for l in range(len(cfg.axle_offsets()))]
    height = cfg.h3 + (0.365 if sim.scenario.contact == "creep" else 0.0)
    moment = -cfg.gravity * (cfg.car_body_mass_for("AW2") * y("car body")
                             + cfg.bogie_mass * sum(bogies) + cfg.wheelset_mass * sum(axles))
    moment += sum(float(P[l].sum()) * axles[l] for l in range(len(axles)))
    moment -= sum(lim[m, 0] * (bogies[m] + theta * height) + lim[m, 1] for m in range(2))
    return float(moment)


@pytest.fixture(scope="module")
def cross_level_csv(tmp_path_factory):
    """Left rail up, right rail down by CROSS_LEVEL / 2, reached over a 20 m cosine ramp
    ahead of the train's start (x = -58 m .. -38 m), then constant."""
    x = np.linspace(-200.0, 400.0, 1201)
    s = np.clip((x + 58.0) / 20.0, 0.0, 1.0)
    ramp = 0.5 - 0.5 * np.cos(np.pi * s)
    d = np.zeros((4, x.size))
    d[0], d[1] = 0.5 * CROSS_LEVEL * ramp, -0.5 * CROSS_LEVEL * ramp
    return str(write_profile_csv(tmp_path_factory.mktemp("xl") / "xl.csv",
                                 MeasuredProfile(x, d)))


@pytest.mark.parametrize("contact", ["rigid", "hertz", "linear", "creep"])
def test_static_cross_level_moves_load_to_the_low_rail(cross_level_csv, contact):
    """10 mm cross-level at 10 km/h, the car on the rigid approach (t = 19-20 s, all axles
    past the ramp): the wheelsets' lateral force in the plane of the rails (the outputs'
    frame with ``tilt_gravity``) sums to the weight component -W theta (W the car's weight:
    the LIM attraction lies normal to the plate), each wheel's force is in that plane, and
    the load transfer sum B (P_R - P_L) is the closed-form roll moment. At the end of the
    run (the car at rest on the rigid exit, still on the cross-level) the transfer is the
    exact roll balance of its simulated displacements within 1 % (``_cross_level_balance``).
    Without ``tilt_gravity`` (the earlier model) the loads stay equal and no lateral force
    appears."""
    cfg = VehicleConfig()
    B = cfg.contact_half_spacing
    theta = CROSS_LEVEL / (2 * B)
    W = cfg.car_mass("AW2") * cfg.gravity
    out = {}
    for tilt in (True, False):
        sim = Simulator(Scenario(speed_kmh=SPEED, n_cars=1, irregularity=cross_level_csv,
                                 contact=contact, tilt_gravity=tilt))
        res = sim.run(seed=1)
        window = (res.time > 19.0) & (res.time < 20.0)
        out[tilt] = {k: res.signals[k][window].mean(axis=0)[0]
                     for k in ("wheel_load", "lateral_force", "wheel_lateral_force")}
        if tilt:
            P_end = res["wheel_load"][-1, 0]
            end = float(np.sum(B * (P_end[:, 1] - P_end[:, 0])))
            assert end == pytest.approx(_cross_level_balance(sim, theta, P_end), rel=0.01)
    P, H, Q = (out[True][k] for k in ("wheel_load", "lateral_force", "wheel_lateral_force"))
    assert float(np.sum(H)) == pytest.approx(-W * theta, rel=0.03)
    if contact != "creep":  # all of H on the flange-side wheel, each in the rail plane
        np.testing.assert_allclose(Q.sum(axis=1), H, atol=1e-6 * W)
    moment = float(np.sum(B * (P[:, 1] - P[:, 0])))
    assert moment == pytest.approx(_closed_form_roll_moment(cfg, "AW2", theta), rel=0.03)
    assert np.all(P[:, 1] > P[:, 0])
    if contact != "creep":  # the earlier model: gravity as constant vertical loads only
        P0, H0 = out[False]["wheel_load"], out[False]["lateral_force"]
        np.testing.assert_allclose(P0[:, 1], P0[:, 0], rtol=1e-3)
        assert np.abs(H0).max() < 1e-3 * W * theta
