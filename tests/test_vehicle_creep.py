"""Tangential wheel-rail contact: oracles of docs/CONTACT.md for its building blocks.

- Kalker's table: the published entries, his asymptotes for a narrow ellipse (a/b -> 0),
  C11 = C22 at Poisson's ratio 0;
- Hertz's ellipse: the closed form of a circular contact, the compression against Zhai's
  constant and the patch length of docs/CONTACT.md;
- the creep law: Kalker's linear law at small creepage, mu N at large creepage (Shen,
  Hedrick and Elkins);
- the contact geometry: a cone's equivalent conicity with the wheelset's roll in closed
  form; a worn arc's conicity against Wickens' leading-order formula;
- the flange's one-sided spring.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from limenv.vehicle import VehicleConfig
from limenv.vehicle.contact import HertzContact
from limenv.vehicle.creep import (
    creep_coefficients,
    creep_forces,
    flange_force,
    hertz_ellipse,
    kalker_coefficients,
    saturation_ratio,
)
from limenv.vehicle.guidance import (
    CreepContact,
    guidance_model,
    linear_guidance,
    tangent_guidance,
    wheelset_guidance,
)
from limenv.vehicle.wheel_profile import (
    RailProfile,
    WheelProfile,
    contact_functions,
    contact_geometry,
    contact_offset_on_rail,
)

E, NU = 206e9, 0.28


@pytest.mark.parametrize(("ratio", "nu", "published"), [
    # Kalker (1990) Table E.3 entries: (C11, C22, C23, C33)
    (1.0, 0.25, (4.12, 3.67, 1.47, 1.19)),
    (0.5, 0.0, (2.88, 2.88, 0.827, 1.74)),
    (0.2, 0.5, (4.81, 2.66, 0.809, 5.66)),
    (2.0, 0.5, (6.11, 5.56, 2.96, 0.650)),
    (10.0, 0.25, (11.7, 12.8, 14.6, 0.526)),
])
def test_kalker_coefficients_reproduce_the_published_table(ratio, nu, published):
    np.testing.assert_allclose(kalker_coefficients(ratio, nu), published, rtol=1e-12)


@pytest.mark.parametrize("nu", [0.0, 0.25, 0.5])
def test_kalker_table_meets_his_narrow_ellipse_asymptotes(nu):
    """a/b -> 0 (Kalker 1967): C11 = pi^2 / (4 (1 - nu)), C22 = pi^2 / 4,
    C23 = pi sqrt(g) / (3 (1 - nu)) (1 + nu (ln(16/g) - 5)), C33 = pi^2 / (16 (1 - nu) g);
    the table's first row (g = 0.1) lies within 8 % of them, and C33 grows as 1/g there
    (the second row's within 8 %): the closed forms check the C33 column independently of
    the table's source."""
    g = 0.1
    c11, c22, c23, c33 = kalker_coefficients(g, nu)
    assert c33 == pytest.approx(math.pi ** 2 / (16 * (1 - nu) * g), rel=0.06)
    assert c33 / kalker_coefficients(2 * g, nu)[3] == pytest.approx(2.0, rel=0.08)
    assert c11 == pytest.approx(math.pi ** 2 / (4 * (1 - nu)), rel=0.02)
    assert c22 == pytest.approx(math.pi ** 2 / 4, rel=0.03)
    assert c23 == pytest.approx(math.pi * math.sqrt(g) / (3 * (1 - nu))
                                * (1 + nu * (math.log(16 / g) - 5)), rel=0.08)


def test_kalker_interpolation_between_rows_and_columns():
    # linear in a/b between rows 0.8 and 0.9 (nu = 0.25 column)
    assert kalker_coefficients(0.85, 0.25)[0] == pytest.approx(0.5 * (3.91 + 4.01), rel=1e-12)
    # Poisson's ratio 0: C11 = C22 everywhere (Kalker)
    for ratio in (0.15, 0.5, 1.0, 1.7, 6.0):
        c = kalker_coefficients(ratio, 0.0)
        assert c[0] == pytest.approx(c[1], rel=1e-12)
    # the quadratic in nu passes through its three columns and stays between them
    c = np.array([kalker_coefficients(1.0, nu)[0] for nu in (0.0, 0.1, 0.25, 0.4, 0.5)])
    assert np.all(np.diff(c) > 0)
    with pytest.raises(ValueError, match="ratio"):
        kalker_coefficients(0.05, 0.25)
    with pytest.raises(ValueError, match="poisson"):
        kalker_coefficients(1.0, 0.6)


def test_hertz_circle_follows_the_closed_form():
    """Equal curvature sums (a sphere of radius R on a plane): a = (3 N R / (4 E*))^(1/3),
    compression a^2 / R, p0 = 3 N / (2 pi a^2)."""
    N, R = 60e3, 0.4
    ell = hertz_ellipse(N, 0.5 / R, 0.5 / R, E, NU)
    e_star = E / (2 * (1 - NU ** 2))
    a = (3 * N * R / (4 * e_star)) ** (1 / 3)
    assert ell.semi_axis_x == pytest.approx(a, rel=1e-12)
    assert ell.semi_axis_y == pytest.approx(a, rel=1e-12)
    assert ell.compression == pytest.approx(a * a / R, rel=1e-12)
    assert ell.peak_pressure == pytest.approx(3 * N / (2 * math.pi * a * a), rel=1e-12)
    near = hertz_ellipse(N, 0.5 / R, 0.5 / R * (1 + 1e-6), E, NU)  # the ellipse branch
    assert near.semi_axis_x == pytest.approx(a, rel=1e-5)
    assert near.compression == pytest.approx(a * a / R, rel=1e-5)


def test_wheel_rail_ellipse_matches_contact_md():
    """Wheel r0 = 0.365 m (cone: flat across) on the 300 mm crown at 55 kN: patch length
    2a of 10-12 mm and a compression within 5 % of Zhai's G P^(2/3) (0.077 mm)."""
    ell = hertz_ellipse(55e3, 0.5 / 0.365, 0.5 / 0.3, E, NU)
    assert 10e-3 <= 2 * ell.semi_axis_x <= 12e-3
    assert ell.semi_axis_x > ell.semi_axis_y  # the smaller curvature sum is along x
    assert ell.compression == pytest.approx(HertzContact().compression(55e3), rel=0.05)
    # swapping the curvatures swaps the axes
    swapped = hertz_ellipse(55e3, 0.5 / 0.3, 0.5 / 0.365, E, NU)
    assert swapped.semi_axis_x == pytest.approx(ell.semi_axis_y, rel=1e-10)


def test_creep_coefficients_scale_with_the_ellipse():
    cc = creep_coefficients(60e3, 0.5 / 0.365, 0.5 / 0.3, E, NU)
    G = E / (2 * (1 + NU))
    a, b = cc.ellipse.semi_axis_x, cc.ellipse.semi_axis_y
    c11, c22, c23, c33 = kalker_coefficients(a / b, NU)
    assert cc.f11 == pytest.approx(G * a * b * c11, rel=1e-12)
    assert cc.f23 == pytest.approx(G * (a * b) ** 1.5 * c23, rel=1e-12)
    assert 5e6 < cc.f22 < 10e6  # docs/CONTACT.md: of order 5-10 MN at 50-60 kN
    # the load scaling is that of a fresh ellipse at the other load
    other = creep_coefficients(90e3, 0.5 / 0.365, 0.5 / 0.3, E, NU)
    np.testing.assert_allclose(cc.at(90e3), [other.f11, other.f22, other.f23, other.f33],
                               rtol=1e-9)


def test_linear_creep_law_is_exact_at_small_creepage():
    f11, f22, f23, f33 = 9.3e6, 8.3e6, 1.8e4, 62.0
    limit = 0.3 * 60e3
    nx, ny, sp = 1e-9, -2e-9, 3e-7
    fx, fy, mz = creep_forces(nx, ny, sp, f11, f22, f23, f33, limit)
    lin = np.array([-f11 * nx, -f22 * ny - f23 * sp, f23 * ny - f33 * sp])
    np.testing.assert_allclose([fx, fy, mz], lin, rtol=1e-6)
    # the deviation from the linear law is beta / 3 to first order
    nx = 1e-4
    fx, _, _ = creep_forces(nx, 0.0, 0.0, f11, f22, f23, f33, limit)
    beta = f11 * nx / limit
    assert fx / (-f11 * nx) == pytest.approx(1 - beta / 3 + beta ** 2 / 27, rel=1e-12)


def test_creep_force_saturates_at_mu_n():
    f11, f22, f23, f33 = 9.3e6, 8.3e6, 1.8e4, 62.0
    limit = 0.3 * 60e3
    for nx, ny in ((0.05, 0.0), (0.0, -0.1), (0.03, 0.04)):
        fx, fy, _ = creep_forces(nx, ny, 0.0, f11, f22, f23, f33, limit)
        assert math.hypot(fx, fy) == pytest.approx(limit, rel=1e-12)
        lin = np.array([-f11 * nx, -f22 * ny])
        np.testing.assert_allclose(np.array([fx, fy]) / limit, lin / np.hypot(*lin), atol=1e-12)
    # continuous at beta = 3 and monotone below it
    assert saturation_ratio(3.0 * limit, limit) * 3.0 == pytest.approx(1.0, rel=1e-12)
    betas = np.linspace(0.0, 3.0, 301)
    sat = [b * saturation_ratio(b * limit, limit) for b in betas]
    assert np.all(np.diff(sat) >= 0.0)
    assert saturation_ratio(1.0, 0.0) == 0.0  # no normal load, no creep force


def test_flange_is_a_one_sided_spring_beyond_the_clearance():
    g, k = 9e-3, 1e8
    assert flange_force(8.9e-3, g, k) == 0.0
    assert flange_force(-8.9e-3, g, k) == 0.0
    assert flange_force(10e-3, g, k) == pytest.approx(-k * 1e-3, rel=1e-12)
    assert flange_force(-10e-3, g, k) == pytest.approx(k * 1e-3, rel=1e-12)


def test_cone_contact_functions_in_closed_form():
    """A cone of slope lambda on a crown of radius R_r: the wheelset's roll phi = dr / (2 b)
    shifts each contact by (r0 + R_r) phi, so r_L - r_R = 2 lambda y / (1 - lambda (r0 +
    R_r) / b); the contact angles are lambda -+ phi."""
    lam, r0, b, Rr = 0.05, 0.365, 0.7465, 0.3
    geo = contact_geometry(WheelProfile(slope=lam), RailProfile(crown_radius=Rr), r0, b)
    closed = lam / (1 - lam * (r0 + Rr) / b)
    assert geo.equivalent_conicity() == pytest.approx(closed, rel=2e-3)
    assert geo.contact_angle == pytest.approx(math.atan(lam), rel=1e-9)
    centre = np.argmin(np.abs(geo.y))
    np.testing.assert_allclose(geo.table[centre], [0.0, math.atan(lam), math.atan(lam), 0.0],
                               atol=1e-9)
    dr, dl, dright, roll = geo.table.T
    np.testing.assert_allclose(dl - dright, 2 * roll, atol=2e-5)
    np.testing.assert_allclose(dr, -dr[::-1], atol=1e-9)  # odd in y


def test_worn_arc_conicity_and_contact_angle_grow_like_wickens():
    """Wickens' leading order for a tread arc R_w on a crown R_r: lambda_e = R_w delta0 /
    (R_w - R_r), d delta / dy = 1 / (R_w - R_r) (the wheelset's roll adds a few %)."""
    prof = WheelProfile(kind="worn_arc", arc_radius=0.5)
    geo = contact_geometry(prof)
    lam_w = 0.5 * math.atan(0.05) / (0.5 - 0.3)
    assert geo.equivalent_conicity() == pytest.approx(lam_w, rel=0.08)
    assert geo.derivative_at_centre()[1] == pytest.approx(1 / (0.5 - 0.3), rel=0.08)
    assert geo.equivalent_conicity() > contact_geometry().equivalent_conicity()


def test_profile_from_points_reproduces_the_cone():
    s = np.linspace(-0.05, 0.05, 201)
    pts = WheelProfile.from_points(s, -0.05 * s)
    a, b = contact_geometry(pts, n=61), contact_geometry(WheelProfile(), n=61)
    np.testing.assert_allclose(a.table, b.table, atol=1e-9)


def test_contact_function_lookup_interpolates_and_holds():
    geo = contact_geometry(n=61)
    for y in (-0.02, -3.33e-3, 0.0, 1.234e-3, 0.02):
        got = contact_functions(y, geo.y0, geo.dy, geo.table)
        want = [np.interp(y, geo.y, geo.table[:, k]) for k in range(4)]
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)
    # the centred contact sits inward of the tilted crown's top (1:20 tread, 1:40 rail)
    assert contact_offset_on_rail(math.atan(0.05)) == pytest.approx(
        0.3 * math.sin(math.atan(0.05) - math.atan(1 / 40)), rel=1e-12)


def test_guidance_tangent_is_kalkers_linear_law_without_spin_load():
    """With f23 = f33 = 0 no creep force acts in the centred state, so the tangent of the
    saturated law is Kalker's linear law exactly (Shen-Hedrick-Elkins has slope 1 at 0; the
    central difference sees its curvature as beta / 3 of the step, 2e-7 here)."""
    loads = np.full((1, 2), 60e3)
    model = guidance_model(CreepContact(), 0.365, loads)
    coef = model.coefficients.copy()
    coef[..., 2:] = 0.0
    model = replace(model, coefficients=coef)
    for speed in (5.0, 25.0):
        (C, K), (Ct, Kt) = linear_guidance(model, speed), tangent_guidance(model, speed, step=1e-9)
        np.testing.assert_allclose(Ct, C, rtol=1e-6, atol=1e-9 * np.abs(C).max())
        np.testing.assert_allclose(Kt, K, rtol=1e-6, atol=1e-6 * np.abs(K).max())


def test_guidance_in_the_centred_state_is_balanced():
    model = guidance_model(CreepContact(), 0.365, np.full((1, 2), 60e3))
    geo = model.geometry
    fy, mz, ql, qr = wheelset_guidance(0.0, 0.0, 0.0, 0.0, 20.0, 0.365, 0.7465, 60e3, 60e3,
                                       model.coefficients[0, 0], model.coefficients[0, 1],
                                       0.3, 9e-3, 1e8, geo.y0, geo.dy, geo.table)
    assert abs(fy) < 1e-6 and abs(mz) < 1e-6
    assert ql == pytest.approx(-qr, rel=1e-12) and ql < 0.0  # each wheel pushed inward
    # deep in the flange the flange spring dominates and pushes the wheelset back
    fy, _, ql, _ = wheelset_guidance(12e-3, 0.0, 0.0, 0.0, 20.0, 0.365, 0.7465, 60e3, 60e3,
                                     model.coefficients[0, 0], model.coefficients[0, 1], 0.3,
                                     9e-3, 1e8, geo.y0, geo.dy, geo.table)
    assert fy < -2.5e5 and ql < -2.5e5


@pytest.mark.parametrize("bad", [{"friction": 0.0}, {"half_spacing": 0.1},
                                 {"flangeway_clearance": -1e-3}, {"poisson": 0.5}])
def test_bad_creep_contact_data_is_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        CreepContact(**bad)


@pytest.mark.parametrize("bad", [{"kind": "lm"}, {"slope": -0.1}, {"arc_radius": 0.0}])
def test_bad_profile_is_refused(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        WheelProfile(**bad)
    with pytest.raises(ValueError, match="points"):
        WheelProfile(kind="points")
    with pytest.raises(ValueError, match="increase"):
        WheelProfile.from_points([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])


def test_vehicle_longitudinal_suspension_is_validated():
    with pytest.raises(ValueError, match="primary_longitudinal_stiffness"):
        VehicleConfig(primary_longitudinal_stiffness=-1.0)
