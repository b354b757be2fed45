"""The reaction plate follows the track's geometry under the whole footprint
(limenv.sim.assembly.plate_table, limenv.sim.stages.lim.plate_clearance): not the
railhead's short waves, and not a tangent plane extrapolated over the motor."""

from __future__ import annotations

import numpy as np
import pytest

from limenv.sim import Scenario, Simulator
from limenv.sim.assembly import plate_stations, plate_table
from limenv.sim.stages import plate_clearance
from limenv.track import MeasuredProfile
from limenv.vehicle.config import VehicleConfig

LIM = VehicleConfig().lim
L = float(LIM.motor_length)
DX = 0.05


def _sine_table(x, amp, wavelength, roll_amp=0.0):
    """(n, 3, 3) wheelset-table values of a vertical sine (and a roll sine)."""
    k = 2 * np.pi / wavelength
    t = np.zeros((x.size, 3, 3))
    t[:, 2, 0] = amp * np.sin(k * x)
    t[:, 1, 0] = roll_amp * np.sin(k * x)
    return t


def test_plate_plane_is_the_least_squares_plane_of_the_track_under_the_footprint():
    """Closed forms for r = A sin(k x): the mean over [-L/2, L/2] is A sin(kx) sinc, the
    least-squares slope 12/L^3 int xi r dxi = A cos(kx) 24/L^3 (sin(kL/2)/k^2 - L/2
    cos(kL/2)/k)."""
    A, lam = 3e-3, 20.0
    k = 2 * np.pi / lam
    x = np.arange(0.0, 200.0, DX)
    p = plate_table(_sine_table(x, A, lam, 1e-3), DX, L)
    inner = (x > 5.0) & (x < 195.0)
    h = 0.5 * L
    mean = A * np.sin(k * x) * np.sin(k * h) / (k * h)
    slope = A * np.cos(k * x) * 24.0 / L**3 * (np.sin(k * h) / k**2 - h * np.cos(k * h) / k)
    np.testing.assert_allclose(p[inner, 0], mean[inner], atol=1e-4 * A)
    np.testing.assert_allclose(p[inner, 1], slope[inner], atol=1e-4 * A * k)
    np.testing.assert_allclose(p[inner, 2], 1e-3 / A * mean[inner], atol=1e-7)
    np.testing.assert_array_equal(p[:, 3], A * np.sin(k * x))


def test_clearance_over_a_long_wave_is_the_closed_form_geometry():
    """A motor at x over a 20 m, 3 mm wave, bogie lowered by dz0 and pitched: the smallest
    gap is min over the footprint of z0 + z_b - pitch xi - r(x + xi) (a dense sampling of
    the closed form), within 2 um; the tangent plane of the centre is off by 0.2 mm."""
    A, lam = 3e-3, 20.0
    k = 2 * np.pi / lam
    x = np.arange(0.0, 200.0, DX)
    plate = plate_table(_sine_table(x, A, lam), DX, L)
    xi = plate_stations(L)
    motor_dofs = np.array([[0, 1, 2]])
    motor_iface = np.array([[0, 1]])
    for xm, zb, pitch in ((57.3, -1e-3, 2e-4), (105.0, 0.5e-3, -1e-4), (62.0, 0.0, 0.0)):
        zbar = np.interp(xm, x, plate[:, 0])
        sbar = np.interp(xm, x, plate[:, 1])
        u1 = np.array([[zb, 0.0, pitch]])
        w1 = np.array([[zbar, 0.0]])  # off the bridge: the plate's plane alone
        rslope = np.array([[sbar, 0.0]])
        row = np.full(1, np.nan)
        collide = plate_clearance(xm, np.zeros(1), np.zeros(2), u1, w1, np.zeros((1, 2, 3)),
                                  rslope, motor_dofs, motor_iface, plate, 0.0, DX, xi,
                                  LIM.design_gap, 0.5 * LIM.motor_width, LIM.min_clearance,
                                  row, 0)
        dense = np.linspace(-0.5 * L, 0.5 * L, 20001)
        exact = np.min(LIM.design_gap + zb - pitch * dense - A * np.sin(k * (xm + dense)))
        assert not collide
        assert row[0] == pytest.approx(exact, abs=2e-6)
        tangent = (LIM.design_gap + zb - A * np.sin(k * xm)
                   - abs(pitch + A * k * np.cos(k * xm)) * 0.5 * L)
        if xm == 57.3:
            assert abs(tangent - exact) > 1e-4


def _profile(x, left_right_vertical):
    d = np.zeros((4, x.size))
    d[0] = d[1] = left_right_vertical
    return MeasuredProfile(x, d)


def _gap_min(irregularity, **kw) -> tuple[float, str]:
    res = Simulator(Scenario(n_cars=1, irregularity=irregularity, **kw)).run(seed=1)
    return float(res.signals["gap_min"].min()), res.status


X = np.arange(-200.0, 400.0, 0.01)


def test_a_short_wave_does_not_tilt_the_plate():
    """0.05 mm, 0.3 m on both rails: the tangent plane tilted by 1 mrad lowered the smallest
    gap by 1.26 mm; over the plate's shape it is lowered by at most the wave's amplitude
    (and the bogie's response to it)."""
    flat, _ = _gap_min("none")
    wave, _ = _gap_min(_profile(X, 0.05e-3 * np.sin(2 * np.pi * X / 0.3)))
    assert flat - wave < 0.1e-3
    assert flat - wave > -0.1e-3


def test_a_dip_with_1_m_ramps_does_not_strike_the_plate_at_30_kmh():
    """A 4 mm dip of both rails, 1 m ramps and 3 m long, on the bridge: the plate dips with the
    track, the gap varies by the part of the dip the bogie's wheelbase does not follow."""
    s = np.clip(np.minimum(X - 40.0, 45.0 - X), 0.0, 1.0)  # 1 m ramps, 3 m at the bottom
    dip = -4e-3 * s
    gmin, status = _gap_min(_profile(X, dip), speed_kmh=30.0)
    assert status == 0  # ok: no strike
    assert gmin > LIM.min_clearance + 2e-3


def test_the_railhead_short_waves_leave_the_smallest_gap_of_the_paper_track():
    """Sato's short waves (0.1-1 m, 0.023 mm RMS) on the paper case's track (china_ballastless,
    hertz contact): the seed's long-wave part is the same sample with or without them
    (limenv.track.make_irregularity), and the smallest gap stays within 0.02 mm (the bogie's
    own response to them; the tangent plane took it from 9.24 to 8.52 mm)."""
    kw = dict(contact="hertz", band=(0.1, 80.0))
    rough, _ = _gap_min("china_ballastless", short_wave="sato", **kw)
    smooth, _ = _gap_min("china_ballastless", short_wave="none", **{**kw, "band": (1.0, 80.0)})
    assert rough == pytest.approx(smooth, abs=0.02e-3)
