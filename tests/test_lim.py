"""LIM normal force: design point, exact integrals vs quadrature, derivatives, flags, checks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from limenv.lim import (
    LimConfig,
    current_factor,
    gap_variables,
    lim_force,
    lim_force_checked,
    lim_generalized_forces,
    linear_stiffness,
)

F0 = 31.96e3  # design force [N] (paper Sec. 3.1)
L, W = 2.4, 0.36  # motor footprint [m] (paper Sec. 3.1)


def paper_density(gap_m: np.ndarray) -> np.ndarray:
    """Paper Eq. 1 held at 6 / 14 mm, scaled so that the level motor at 10 mm gives F0 [N/m^2]."""
    z = np.clip(1e3 * np.asarray(gap_m), 6.0, 14.0)
    fit = 0.3408 * z**2 - 9.5308 * z + 150.02
    return F0 / (L * W) * fit / (0.3408 * 100.0 - 9.5308 * 10.0 + 150.02)


def inverse_square_density(gap_m: np.ndarray, ge0: float = 0.020) -> np.ndarray:
    return F0 / (L * W) * (ge0 / (ge0 + np.asarray(gap_m) - 0.010)) ** 2


def _pieces(lo: float, hi: float, cuts) -> list[tuple[float, float]]:
    pts = sorted({lo, hi, *[c for c in cuts if lo < c < hi]})
    return list(zip(pts[:-1], pts[1:], strict=False))


def reference_integrals(density, dz, sx, sy, kinks=(0.006, 0.014), n=12):
    """(F, M_y, M_x) by Gauss-Legendre on pieces split exactly at the density's kink lines
    (every piece is smooth, polynomial for the paper law), independent of the kernel."""
    x, w = np.polynomial.legendre.leggauss(n)
    gc = 0.010 + dz
    xi_cuts = [(k - gc - s * sy * W / 2) / sx for k in kinks for s in (-1, 1)] if sx else []
    out = np.zeros(3)
    for a, b in _pieces(-L / 2, L / 2, xi_cuts):
        xis = 0.5 * (a + b) + 0.5 * (b - a) * x
        for xi, wx in zip(xis, 0.5 * (b - a) * w, strict=True):
            eta_cuts = [(k - gc - sx * xi) / sy for k in kinks] if sy else []
            for c, d in _pieces(-W / 2, W / 2, eta_cuts):
                eta = 0.5 * (c + d) + 0.5 * (d - c) * x
                f = density(gc + sx * xi + sy * eta) * wx * 0.5 * (d - c) * w
                out += [f.sum(), (xi * f).sum(), (eta * f).sum()]
    return out


def brute_force_integrals(density, dz, sx, sy, nx=2400, ny=240):
    xi = (np.arange(nx) + 0.5) / nx * L - L / 2
    eta = (np.arange(ny) + 0.5) / ny * W - W / 2
    X, E = np.meshgrid(xi, eta, indexing="ij")
    f = density(0.010 + dz + sx * X + sy * E) * (L / nx) * (W / ny)
    return np.array([f.sum(), (X * f).sum(), (E * f).sum()])


# (dz, slope_x, slope_y): inside the range, straddling one end, both ends, beyond both ends
TILTED = [(0.001, 0.002, 0.004), (-0.0015, -0.0015, 0.003), (0.003, 0.0008, -0.006),
          (-0.003, 0.0012, 0.0), (0.0, 0.0, 0.02), (0.0, 0.006, -0.012),
          (0.005, -0.0004, 0.001), (-0.002, 0.0, -0.009), (-0.0025, 0.0015, 0.004),
          (0.0035, -0.001, 0.005), (0.0, 0.004, 0.01)]


def test_design_force_and_level_values():
    r = lim_force_checked(0.0, 0.0, 0.0)
    assert r.force == pytest.approx(F0, rel=1e-12)
    assert not r.out_of_range and not r.collision
    assert r.min_gap == pytest.approx(0.010)
    # paper Eq. 1 at 12 mm, level: F0 f(12)/f(10) = 31.96 * 84.7256 / 88.792
    assert lim_force_checked(0.002, 0.0, 0.0).force == pytest.approx(F0 * 84.7256 / 88.792, rel=1e-12)
    inv = LimConfig(law="inverse_square")
    assert lim_force_checked(0.0, 0.0, 0.0, 1.0, inv).force == pytest.approx(F0, rel=1e-12)
    assert lim_force_checked(0.003, 0.0, 0.0, 1.0, inv).force == pytest.approx(
        F0 * (20.0 / 23.0) ** 2, rel=1e-12)


@pytest.mark.parametrize("state", TILTED)
def test_paper_law_equals_fine_quadrature(state):
    r = lim_force_checked(*state)
    ref = reference_integrals(paper_density, *state)
    got = np.array([r.force, r.moment_y, r.moment_x])
    scale = np.array([F0, F0 * L, F0 * W])
    np.testing.assert_allclose(got / scale, ref / scale, rtol=0.0, atol=1e-9)
    # the piecewise oracle itself against a plain midpoint rule
    brute = brute_force_integrals(paper_density, *state)
    np.testing.assert_allclose(brute / scale, ref / scale, rtol=0.0, atol=2e-5)


@pytest.mark.parametrize("state", TILTED[:5])
def test_inverse_square_equals_fine_quadrature(state):
    cfg = LimConfig(law="inverse_square")
    r = lim_force_checked(*state, 1.0, cfg)
    ref = reference_integrals(inverse_square_density, *state, kinks=(), n=60)
    scale = np.array([F0, F0 * L, F0 * W])
    np.testing.assert_allclose(np.array([r.force, r.moment_y, r.moment_x]) / scale,
                               ref / scale, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("law", ["paper", "inverse_square"])
@pytest.mark.parametrize("state", TILTED)
def test_derivatives_equal_finite_differences(law, state):
    cfg = LimConfig(law=law)
    r = lim_force_checked(*state, 1.0, cfg)
    h = 1e-7
    fd = np.zeros((3, 3))
    for j in range(3):
        plus, minus = list(state), list(state)
        plus[j] += h
        minus[j] -= h
        rp, rm = lim_force_checked(*plus, 1.0, cfg), lim_force_checked(*minus, 1.0, cfg)
        fd[:, j] = (np.array([rp.force, rp.moment_y, rp.moment_x])
                    - np.array([rm.force, rm.moment_y, rm.moment_x])) / (2 * h)
    scale = np.abs(linear_stiffness(cfg)).max()
    np.testing.assert_allclose(r.jacobian / scale, fd / scale, rtol=0.0, atol=1e-7)
    # the attraction derives from a potential of the gap field: symmetric Jacobian
    np.testing.assert_allclose(r.jacobian, r.jacobian.T, rtol=0.0, atol=1e-9 * scale)


@pytest.mark.parametrize("law", ["paper", "inverse_square"])
@pytest.mark.parametrize("dz", [-0.006, -0.002, 0.0, 0.003, 0.006])
def test_moments_vanish_for_level_motor(law, dz):
    r = lim_force_checked(dz, 0.0, 0.0, 1.0, LimConfig(law=law))
    assert abs(r.moment_x) < 1e-9 * F0 and abs(r.moment_y) < 1e-9 * F0
    assert r.force > 0.0


def test_density_held_outside_valid_range_and_flags():
    f6 = F0 * (0.3408 * 36 - 9.5308 * 6 + 150.02) / 88.792
    f14 = F0 * (0.3408 * 196 - 9.5308 * 14 + 150.02) / 88.792
    low = lim_force_checked(-0.005, 0.0, 0.0)  # 5 mm level: held at 6 mm
    assert low.force == pytest.approx(f6, rel=1e-12)
    assert np.all(low.jacobian == 0.0) and low.out_of_range and not low.collision
    high = lim_force_checked(0.008, 0.0, 0.0)  # 18 mm: held at 14 mm, no rise
    assert high.force == pytest.approx(f14, rel=1e-12) and high.out_of_range
    inside = lim_force_checked(0.0, 0.0, 0.01)  # edges at 8.2 / 11.8 mm
    assert not inside.out_of_range
    # min gap over the footprint: 10 - 1.2*2.5 - 0.18*5 = 6.1 mm; collision at <= 3 mm
    tilted = lim_force_checked(0.0, 0.0025, 0.005)
    assert tilted.min_gap == pytest.approx(0.0061, abs=1e-15)
    assert lim_force_checked(-0.007, 0.0, 0.0).collision
    assert not lim_force_checked(-0.0069, 0.0, 0.0).collision
    assert not lim_force_checked(-0.005, 0.001, 0.0).collision  # 5 - 1.2 = 3.8 mm
    assert lim_force_checked(-0.005, 0.002, 0.0).collision  # 5 - 2.4 = 2.6 mm

def test_current_factor_scales_everything():
    p = LimConfig().kernel_params()
    a = np.array(lim_force(0.001, 0.002, -0.003, 1.0, p)[:12])
    b = np.array(lim_force(0.001, 0.002, -0.003, 0.64, p)[:12])
    np.testing.assert_allclose(b, 0.64 * a, rtol=1e-14)
    assert current_factor(0.8) == pytest.approx(0.64)
    assert lim_force_checked(0.0, 0.0, 0.0, current_factor(1.1)).force == pytest.approx(1.21 * F0)


def test_force_pair_on_bogie_and_plate_sums_to_zero():
    dz, sx, sy = gap_variables(-0.002, 0.004, 0.001, 0.0005, 0.0015)
    assert (dz, sx, sy) == pytest.approx((-0.0025, -0.001, 0.0025))
    r = lim_force_checked(dz, sx, sy)
    bz, broll, bpitch, pz, proll = lim_generalized_forces(r.force, r.moment_y, r.moment_x)
    assert bz == -r.force and bz + pz == 0.0 and broll + proll == 0.0
    assert bpitch == r.moment_y
    # virtual work: a bogie roll increment opens the gap at +eta, the roll force is -M_x
    h = 1e-7
    up = lim_force_checked(*gap_variables(-0.002, 0.004 + h, 0.001, 0.0005, 0.0015))
    assert broll == pytest.approx(-r.moment_x)
    assert (up.force - r.force) / h == pytest.approx(r.jacobian[0, 2], rel=1e-5)


def test_linear_stiffness_closed_form():
    slope = (2 * 0.3408 * 10 - 9.5308) / 88.792 * 1e3  # paper Eq. 1: (df/dZ)/f per metre
    J = linear_stiffness()
    np.testing.assert_allclose(np.diag(J), F0 * slope * np.array([1.0, L**2 / 12, W**2 / 12]),
                               rtol=1e-12)
    assert J[0, 1] == J[0, 2] == J[1, 2] == 0.0
    Ji = linear_stiffness(LimConfig(law="inverse_square"))
    assert Ji[0, 0] == pytest.approx(-2 * F0 / 0.020, rel=1e-12)


@pytest.mark.parametrize("kwargs, name", [
    ({"law": "cubic"}, "law"), ({"design_gap": 0.02}, "design_gap"),
    ({"motor_width": 0.0}, "motor_width"), ({"min_clearance": 0.011}, "min_clearance"),
    ({"valid_gap_max": 0.005}, "valid_gap_max"), ({"design_force": math.nan}, "design_force"),
])
def test_bad_config_names_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        LimConfig(**kwargs)


@pytest.mark.parametrize("args, name", [
    ((math.nan, 0.0, 0.0, 1.0), "dz"), ((0.0, 0.5, 0.0, 1.0), "slope_x"),
    ((0.0, 0.0, math.inf, 1.0), "slope_y"), ((0.0, 0.0, 0.0, -1.0), "current_factor"),
])
def test_bad_call_names_parameter(args, name):
    with pytest.raises(ValueError, match=name):
        lim_force_checked(*args)


def test_kernel_parameter_positions_name_the_config_fields():
    """The compiled force law reads ``kernel_params()`` by the named positions of
    ``limenv.lim.force``; each holds the configuration value of its name."""
    import numpy as np

    from limenv.lim import LimConfig
    from limenv.lim import force as f

    cfg = LimConfig()
    p = cfg.kernel_params()
    c0, c1, c2 = cfg.density_coefficients()
    expect = {f.P_Z0: cfg.design_gap, f.P_LENGTH: cfg.motor_length, f.P_WIDTH: cfg.motor_width,
              f.P_C0: c0, f.P_C1: c1, f.P_C2: c2, f.P_GAP_MIN: cfg.valid_gap_min,
              f.P_GAP_MAX: cfg.valid_gap_max, f.P_CLEARANCE: cfg.min_clearance,
              f.P_F0: cfg.design_force, f.P_GE0: cfg.effective_gap}
    for pos, value in expect.items():
        assert p[pos] == value
    n = int(p[f.P_N_GAUSS])
    nodes, weights = np.polynomial.legendre.leggauss(n)
    np.testing.assert_array_equal(p[f.P_NODES:f.P_NODES + n], nodes)
    np.testing.assert_array_equal(p[f.P_NODES + n:f.P_NODES + 2 * n], weights)
