"""The frame's roll acceleration at the ends of the cant ramps (limenv.sim.curve), against a
twin in absolute (inertial) coordinates that never sees an acceleration of the track."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from limenv.sim import curve
from limenv.sim.curve import CurveGrid, curve_forcing
from limenv.track.alignment import Alignment
from limenv.vehicle import VehicleConfig

B0 = 0.75  # half the contact-point distance the cant is over [m]
R0 = 0.42  # axle height above the rail [m]
RAMP = (-30.0, 10.0)  # the cant ramp [m]: 0 before, CANT after
CANT = 0.12  # [m]


def _body_on_springs(cfg: VehicleConfig):
    """A car body (mass, roll inertia and centre-of-gravity height of ``cfg``) on a lateral
    spring-damper at the secondary suspension's height ``a`` and a roll spring-damper,
    joined to a base, the "wheelset 0" at the car body's station, that follows the track.

    Coordinates (limenv.sim.curve's convention): lateral ``y`` of a body's centre of
    gravity at the height ``z`` above the rail, its roll ``theta``; a roll ``theta`` about
    the rail-level origin moves a point at the height ``z`` by ``-z theta``. The spring's
    stretch between the body's point at ``a`` and the base's is
    ``s = (y_c - (a - z_c) theta_c) - (y_w - (a - r0) theta_w)``, the roll spring's
    ``theta_c - theta_w``; K = k_y s s^T + k_r r r^T (and C alike) strains nothing under
    a rigid roll of both about the rail (y = -z phi, theta = phi)."""
    zc = R0 + cfg.h3 + cfg.h2 + cfg.h1
    a = R0 + cfg.h3
    s = np.array([1.0, -(a - zc), -1.0, a - R0])
    r = np.array([0.0, 1.0, 0.0, -1.0])
    K = 6.0e5 * np.outer(s, s) + 3.0e6 * np.outer(r, r)
    C = 3.0e4 * np.outer(s, s) + 5.0e4 * np.outer(r, r)
    M = np.diag([cfg.car_body_mass, cfg.car_body_roll_inertia])
    car = _Car(M=M, K=K[:2, :2], K_uw=K[:2, 2:], K_ww=K[2:, 2:], C=C[:2, :2], C_uw=C[:2, 2:],
               C_ww=C[2:, 2:], M_ww=np.diag([cfg.wheelset_mass, cfg.wheelset_roll_inertia]))
    return car, zc, K, C


class _Car:
    """The car interface limenv.sim.curve reads: one body over one wheelset, no gravity."""

    dof_names = ("car body y", "car body roll")
    iface_names = ("wheelset 0 y", "wheelset 0 roll")
    n_free, n_iface = 2, 2
    gravity = 0.0
    creep = None
    contact_half_spacing = B0

    def __init__(self, **matrices):
        self.__dict__.update(matrices)


class _Frames:
    """limenv.sim.curve's stations of the body and the base: both at the car centre."""

    h1, h2, h3 = VehicleConfig().h1, VehicleConfig().h2, VehicleConfig().h3

    @staticmethod
    def axle_offsets():
        return [0.0]

    @staticmethod
    def bogie_offsets():
        return [6.0, -6.0]


def _phi(x):
    """The track plane's roll -h / (2 b0) along the station, piecewise linear."""
    return -np.interp(x, RAMP, (0.0, CANT)) / (2 * B0)


def _absolute(M, K, C, v, x0, t_end):
    """The body in absolute coordinates over the base's prescribed absolute motion
    w(t) = (-r0 phi, phi) at x = x0 + v t: M U'' + C_uu U' + K_uu U = -K_uw w - C_uw w'.
    The base enters through its displacement and velocity only (piecewise linear and
    piecewise constant); each piece between the ramp ends is integrated on its own, the
    state continuous across. Returns (t, U, U')."""
    Kuu, Kuw, Cuu, Cuw = K[:2, :2], K[:2, 2:], C[:2, :2], C[:2, 2:]
    slope = -CANT / (RAMP[1] - RAMP[0]) / (2 * B0)

    def rhs(t, z, dphi):
        x = x0 + v * t
        w = np.array([-R0, 1.0]) * _phi(x)
        wd = np.array([-R0, 1.0]) * v * dphi
        acc = np.linalg.solve(M, -Kuw @ w - Cuw @ wd - Kuu @ z[:2] - Cuu @ z[2:])
        return np.concatenate([z[2:], acc])

    cuts = [0.0] + [(k - x0) / v for k in RAMP] + [t_end]
    state, ts, zs = np.zeros(4), [], []
    for i, (t0, t1) in enumerate(zip(cuts[:-1], cuts[1:], strict=True)):
        dphi = slope if i == 1 else 0.0
        sol = solve_ivp(rhs, (t0, t1), state, args=(dphi,), method="DOP853", rtol=1e-11,
                        atol=1e-14, dense_output=True)
        grid = np.arange(np.ceil(t0 / 1e-3), np.floor(t1 / 1e-3) + 1) * 1e-3
        ts.append(grid)
        zs.append(sol.sol(grid).T)
        state = sol.y[:, -1]
    t, z = np.concatenate(ts), np.vstack(zs)
    keep = np.concatenate([[True], np.diff(t) > 0])
    return t[keep], z[keep, :2], z[keep, 2:]


def _relative(car, v, x0, t_end, ts):
    """The body in the track frame: M u'' + C u' + K u = f(x), f the curve's forcing of
    limenv.sim.curve sampled on its grid (0.1 m) and interpolated linearly between the
    points, as the step does; rigid track (the base's relative coordinates are zero)."""
    al = Alignment(np.array([-200.0, RAMP[0], RAMP[1], 200.0]), np.zeros(4),
                   np.array([0.0, 0.0, CANT, CANT]))
    grid = CurveGrid(al, x0 - 1.0, 0.1, int((v * t_end + 2.0) / 0.1) + 1, B0, R0)
    f = curve_forcing(car, _Frames, grid, v, grid.x)[:, :2]
    Minv = np.linalg.inv(car.M)

    def rhs(t, z):
        x = x0 + v * t
        fx = np.array([np.interp(x, grid.x, f[:, j]) for j in range(2)])
        return np.concatenate([z[2:], Minv @ (fx - car.K @ z[:2] - car.C @ z[2:])])

    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(4), method="DOP853", rtol=1e-11, atol=1e-14,
                    t_eval=ts, max_step=0.02 / v)
    return sol.y[:2].T, sol.y[2:].T


@pytest.mark.parametrize("kmh", [55.0, 70.0])
def test_relative_response_plus_frame_equals_absolute_twin(kmh, monkeypatch):
    """A car body on lateral and roll springs over a base that rolls with the track, run
    through a 40 m ramp to 120 mm cant (straight, no gravity: the kinematics alone). The
    absolute twin integrates the inertial equations with the base's prescribed motion (the
    ramp ends are kinks of the base's displacement, no impulse appears); the track-frame
    model integrates limenv.sim.curve's forcing. The relative response plus the frame's own
    motion (lateral -z_c phi, roll phi at the body's station) equals the absolute one within
    1 % of the suspension's own motion (its peak, 17-19 mm lateral and 4.4-4.7 mrad roll;
    measured: 0.25 % lateral and 0.62 % roll at 55 km/h, 0.30 % and 0.70 % at 70 km/h, the
    impulse spread over the table's 2 dx). Without the roll acceleration's term nothing
    excites the suspension here (the body's frame is the base's): the error is 100 %."""
    cfg = VehicleConfig()
    car, zc, K, C = _body_on_springs(cfg)
    v = kmh / 3.6
    x0 = RAMP[0] - 5.0
    t_end = (RAMP[1] + 25.0 - x0) / v
    t, U, Ud = _absolute(np.asarray(car.M), K, C, v, x0, t_end)
    frame = np.stack([-zc * _phi(x0 + v * t), _phi(x0 + v * t)], axis=1)
    u, _ = _relative(car, v, x0, t_end, t)
    scale = np.abs(U - frame).max(axis=0)  # the suspension's own motion
    err = np.abs(u + frame - U).max(axis=0) / scale
    assert np.all(err < 1e-2), err
    # the forcing without the frame's roll acceleration (as it was before it was modelled)
    monkeypatch.setattr(curve, "_roll_curvature", lambda grid, x: np.zeros(np.shape(x)))
    u_old, _ = _relative(car, v, x0, t_end, t)
    old = np.abs(u_old + frame - U).max(axis=0) / scale
    assert np.all(old > 0.5), old


def test_kernel_equals_dense_twin_at_a_ramp_end():
    """Two cars on a rough straight track whose cant starts to rise (100 mm over 20 m) where
    the front car's centre passes, 140 steps into the 300: the kernel (the curve's table, the
    ramp end's impulse as the second difference of phi over the 0.1 m grid, interpolated)
    and the dense twin (each kink of the cant an impulse, projected on the hat functions of
    the same grid) agree on the deck to 3e-6 relative (measured 1.2e-6; 6e-3 with the
    forcing as it was, without the roll acceleration) and on the cars to 5e-4 (measured
    3.1e-4; 1.6 without it). The cars' figure is set by the bogies' roll, which differs by as
    much with the roll acceleration left out of both: a gap of the cant ramp's other terms
    (it grows on a finer table, 2.2e-5 at 0.05 m), hidden on the transition by the larger
    versine motions."""
    from test_sim_kernel import _against_dense_twin

    worst = {"diff": 0.0, "scale": 0.0}

    def deck(out, b, twin):
        worst["diff"] = max(worst["diff"], np.abs(b.state.q[0] - twin.q).max())
        worst["scale"] = max(worst["scale"], np.abs(twin.q).max())

    al = Alignment(np.array([-200.0, -6.5, 13.5, 300.0]), np.zeros(4),
                   np.array([0.0, 0.0, 0.1, 0.1]))
    out, b = _against_dense_twin("rigid", {}, deck, rel=5e-4, alignment=al)
    assert worst["diff"] < 3e-6 * worst["scale"]
    names = list(b.car.dof_names)
    assert abs(b.state.u[0, 0, names.index("car body roll")]) > 1e-3
