"""Irregularity spectra and spectral-representation samples (limenv.track)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from limenv.track import (
    COMPONENTS,
    SPECTRUM_NAMES,
    GermanSpectrum,
    band_rms,
    get_spectrum,
    make_irregularity,
)

HALF_SPACING = 0.7175  # paper 2B = 1.435 m [m]


def quad_rms_mm(spectrum, component, band):
    """sqrt(integral of S over the wavelength band) by adaptive quadrature [mm]."""
    w_lo, w_hi = 2 * math.pi / band[1], 2 * math.pi / band[0]
    cuts = sorted(w for w in spectrum.breakpoints(component) if w_lo < w < w_hi)
    edges = [w_lo, *cuts, w_hi]
    total = sum(quad(lambda w: float(spectrum.psd(component, w)), a, b, limit=200,
                     epsrel=1e-11)[0] for a, b in zip(edges[:-1], edges[1:], strict=True))
    return math.sqrt(total) * 1e3


# Published RMS values [mm] (docs/REFERENCE-DATA.md 3.1, 3.2, 3.3 and 3.4): (spectrum, component,
# band [m], value, half a unit of its last printed digit).
PUBLISHED_RMS = [
    ("fra6", "vertical", (2, 50), 2.298, 0.0005),
    ("fra6", "alignment", (2, 50), 2.30, 0.005),
    ("fra6", "cross_level", (2, 50), 2.40, 0.005),
    ("fra6", "vertical", (1.524, 304.8), 6.29, 0.005),
    ("fra5", "vertical", (2, 50), 5.71, 0.005),
    ("fra5", "alignment", (2, 50), 3.44, 0.005),
    ("fra5", "cross_level", (2, 50), 4.01, 0.005),
    ("fra5", "vertical", (1.524, 304.8), 15.6, 0.05),
    ("german_low", "vertical", (2, 80), 2.07, 0.005),
    ("german_high", "vertical", (2, 80), 3.39, 0.005),
    ("china_ballastless", "vertical", (2, 200), 1.22, 0.005),
    ("china_ballastless", "alignment", (2, 200), 0.67, 0.005),
    ("china_ballastless", "cross_level", (2, 200), 0.52, 0.005),
    ("china_ballastless", "gauge", (2, 200), 0.34, 0.005),
]


@pytest.mark.parametrize(("name", "component", "band", "value", "tol"), PUBLISHED_RMS)
def test_psd_integral_matches_published_rms(name, component, band, value, tol):
    spectrum = get_spectrum(name)
    rms = quad_rms_mm(spectrum, component, band)
    assert rms == pytest.approx(value, abs=tol * 1.01)
    assert band_rms(spectrum, component, band) * 1e3 == pytest.approx(rms, rel=1e-8)


def test_german_formulas_and_cross_level_angle():
    # ORE B176 forms typed from docs/REFERENCE-DATA.md 3.2 (low interference).
    w = np.array([0.05, 0.3, 1.0, 4.0])
    wc, wr, ws, b = 0.8246, 0.0206, 0.4380, 0.75
    a_v, a_a, a_g = 4.032e-7, 2.119e-7, 5.32e-8
    den = (w**2 + wr**2) * (w**2 + wc**2)
    s = GermanSpectrum("low")
    np.testing.assert_allclose(s.psd("vertical", w), a_v * wc**2 / den, rtol=1e-13)
    np.testing.assert_allclose(s.psd("alignment", w), a_a * wc**2 / den, rtol=1e-13)
    np.testing.assert_allclose(s.psd("gauge", w), a_g * wc**2 * w**2 / (den * (w**2 + ws**2)),
                               rtol=1e-13)
    angle = (a_v / b**2) * wc**2 * w**2 / (den * (w**2 + ws**2))
    np.testing.assert_allclose(s.cross_level_angle_psd(w), angle, rtol=1e-13)
    # Height difference Delta = 2 b theta.
    np.testing.assert_allclose(s.psd("cross_level", w), 4 * b**2 * angle, rtol=1e-13)


def test_china_spectrum_continuous_at_breakpoints():
    s = get_spectrum("china_ballastless")
    for component in COMPONENTS:
        for w_b in s.breakpoints(component):
            below, above = s.psd(component, w_b * (1 - 1e-9)), s.psd(component, w_b * (1 + 1e-9))
            assert above == pytest.approx(below, rel=5e-3), (component, w_b)


def test_china_units_cycles_to_radians():
    # S(f) = A / f^k [mm^2/(1/m)] at f = 0.1 1/m (third vertical segment) -> S(W) = S(f)/(2 pi).
    s = get_spectrum("china_ballastless")
    expected = 1.9784e-2 / 0.1**1.3643 / (2 * math.pi) * 1e-6
    assert float(s.psd("vertical", 2 * math.pi * 0.1)) == pytest.approx(expected, rel=1e-12)


def test_registry_names_and_unknown_name():
    assert set(SPECTRUM_NAMES) == {f"fra{c}" for c in range(1, 7)} | {
        "german_low", "german_high", "china_ballastless", "none"}
    for name in SPECTRUM_NAMES:
        assert get_spectrum(name).name == name
    with pytest.raises(ValueError, match=r"spectrum must be one of .*'fra1'.*'none'.*'fra7'"):
        get_spectrum("fra7")


def test_fra_classes_order_roughness():
    # Class 1 is the roughest track, class 6 the smoothest (Garg & Dukkipati).
    rms = [band_rms(get_spectrum(f"fra{c}"), "vertical", (1, 80)) for c in range(1, 7)]
    assert all(a > b for a, b in zip(rms[:-1], rms[1:], strict=True))


@pytest.mark.parametrize("jitter", [False, True])
@pytest.mark.parametrize("name", ["fra6", "german_low"])
def test_long_sample_rms_matches_psd_integral(name, jitter):
    sample = make_irregularity(name, np.random.default_rng(7), 0.0, 20_000.0, jitter=jitter)
    values = sample.components_on_grid(0.0, 0.05, 400_000)
    spectrum = get_spectrum(name)
    for component in COMPONENTS:
        rms = np.sqrt(np.mean(getattr(values, component) ** 2)) * 1e3
        assert rms == pytest.approx(quad_rms_mm(spectrum, component, (1, 80)), rel=0.02), component


def test_fra6_vertical_2_50_sample_against_published_target():
    # docs/REFERENCE-DATA.md 3.4: class 6 vertical, lambda 2-50 m, 20 km sample -> 2.298 mm.
    sample = make_irregularity("fra6", np.random.default_rng(3), 0.0, 20_000.0, (2.0, 50.0))
    z = sample.components_on_grid(0.0, 0.1, 200_000).vertical
    assert np.sqrt(np.mean(z**2)) * 1e3 == pytest.approx(2.298, rel=0.01)


def test_same_seed_same_sample_different_seed_differs():
    x = np.linspace(0.0, 300.0, 701)
    a = make_irregularity("fra6", np.random.default_rng(11), 0.0, 300.0, jitter=True)
    b = make_irregularity("fra6", np.random.default_rng(11), 0.0, 300.0, jitter=True)
    c = make_irregularity("fra6", np.random.default_rng(12), 0.0, 300.0, jitter=True)
    np.testing.assert_array_equal(a.harmonics, b.harmonics)
    np.testing.assert_array_equal(np.stack(a.rails(x)), np.stack(b.rails(x)))
    for ra, rc in zip(a.rails(x), c.rails(x), strict=True):
        assert np.max(np.abs(ra - rc)) > 0.1 * np.std(ra)


def naive_components(sample, x):
    """Obvious double loop over points and bins (twin of the vectorised evaluators)."""
    out = np.zeros((4, x.size))
    amp, phase = np.abs(sample.coefficients), np.angle(sample.coefficients)
    for i, xi in enumerate(x):
        for k, w in enumerate(sample.wavenumbers):
            out[:, i] += amp[:, k] * np.cos(w * xi + phase[:, k])
    return out


@pytest.mark.parametrize("jitter", [False, True])
def test_evaluators_match_naive_sum(jitter):
    sample = make_irregularity("german_high", np.random.default_rng(5), 10.0, 60.0, (1.0, 20.0),
                               jitter=jitter)
    x = np.array([-3.7, 10.0, 12.345, 59.9, 250.0])
    expected = naive_components(sample, x)
    np.testing.assert_allclose(np.stack(sample.components(x)), expected, rtol=0, atol=1e-15)
    grid = sample.components_on_grid(10.0, 0.037, 1000)
    np.testing.assert_allclose(np.stack(grid)[:, ::97],
                               naive_components(sample, 10.0 + 0.037 * np.arange(0, 1000, 97)),
                               rtol=0, atol=1e-15)


@pytest.mark.parametrize("jitter", [False, True])
def test_derivatives_match_finite_differences(jitter):
    sample = make_irregularity("fra5", np.random.default_rng(2), 0.0, 200.0, jitter=jitter)
    x, h = np.linspace(1.0, 199.0, 301), 1e-4
    r0, rp, rm = (np.stack(sample.rails(x + s)) for s in (0.0, h, -h))
    d1, d2 = np.stack(sample.rails(x, 1)), np.stack(sample.rails(x, 2))
    # Central differences: truncation ~ (h W)^2 / 6 relative, W <= 2 pi rad/m.
    scale1, scale2 = np.max(np.abs(d1)), np.max(np.abs(d2))
    np.testing.assert_allclose((rp - rm) / (2 * h), d1, rtol=0, atol=1e-6 * scale1)
    np.testing.assert_allclose((rp - 2 * r0 + rm) / h**2, d2, rtol=0, atol=1e-4 * scale2)


def test_rails_from_components_mapping():
    sample = make_irregularity("china_ballastless", np.random.default_rng(4), 0.0, 100.0)
    x = np.linspace(0.0, 100.0, 57)
    c, r = sample.components(x), sample.rails(x)
    np.testing.assert_allclose(r.z_left - r.z_right, c.cross_level, atol=1e-16)
    np.testing.assert_allclose(0.5 * (r.z_left + r.z_right), c.vertical, atol=1e-16)
    np.testing.assert_allclose(r.y_left - r.y_right, c.gauge, atol=1e-16)
    np.testing.assert_allclose(0.5 * (r.y_left + r.y_right), c.alignment, atol=1e-16)


@pytest.mark.parametrize("jitter", [False, True])
def test_wheelset_table_consistent_with_rails(jitter):
    sample = make_irregularity("fra6", np.random.default_rng(9), -50.0, 350.0, jitter=jitter)
    x0, dx, n = -48.3, 0.025, 16_000
    table = sample.wheelset_table(x0, dx, n, HALF_SPACING)
    assert table.shape == (n, 3, 3)
    idx = np.arange(0, n, 37)
    x = x0 + dx * idx
    for p in range(3):
        r = sample.rails(x, p)
        expected = np.stack([0.5 * (r.y_left + r.y_right),
                             (r.z_left - r.z_right) / (2 * HALF_SPACING),
                             0.5 * (r.z_left + r.z_right)], axis=1)
        scale = np.max(np.abs(expected))
        np.testing.assert_allclose(table[idx, :, p], expected, rtol=0, atol=1e-11 * scale)


def test_sample_is_periodic_and_checks_coverage():
    sample = make_irregularity("fra6", np.random.default_rng(1), 0.0, 400.0)
    assert sample.period == pytest.approx(400.0)
    x = np.linspace(0.0, 80.0, 41)
    np.testing.assert_allclose(np.stack(sample.rails(x + sample.period)),
                               np.stack(sample.rails(x)), rtol=0, atol=1e-14)
    sample.check_coverage(10.0, 410.0)
    with pytest.raises(ValueError, match="exceeds the sample period"):
        sample.check_coverage(0.0, 500.0)


def test_band_limits_frequencies():
    sample = make_irregularity("fra3", np.random.default_rng(1), 0.0, 1000.0, (2.0, 40.0),
                               jitter=True)
    w = sample.wavenumbers
    assert np.all(w >= 2 * math.pi / 40.0) and np.all(w <= 2 * math.pi / 2.0)
    assert np.unique(sample.harmonics).size == sample.n_bins


def test_none_spectrum_is_flat():
    sample = make_irregularity("none", np.random.default_rng(1), 0.0, 400.0)
    assert not np.any(sample.wheelset_table(0.0, 0.05, 100, HALF_SPACING))
    assert not np.any(np.stack(sample.rails(np.linspace(0, 10, 5), 2)))


def test_invalid_arguments():
    rng = np.random.default_rng(0)
    with pytest.raises(ValueError, match="band"):
        make_irregularity("fra6", rng, 0.0, 100.0, (80.0, 1.0))
    with pytest.raises(ValueError, match="period"):
        make_irregularity("fra6", rng, 0.0, 100.0, period=50.0)
    with pytest.raises(ValueError, match="x_start < x_end"):
        make_irregularity("fra6", rng, 100.0, 0.0)
    with pytest.raises(TypeError, match="Generator"):
        make_irregularity("fra6", 1, 0.0, 100.0)
    with pytest.raises(ValueError, match="spectrum must be one of"):
        make_irregularity("fra0", rng, 0.0, 100.0)
    sample = make_irregularity("fra6", rng, 0.0, 100.0)
    with pytest.raises(ValueError, match="deriv"):
        sample.rails(1.0, 3)
    with pytest.raises(ValueError, match="half_spacing"):
        sample.wheelset_table(0.0, 0.05, 10, 0.0)
    with pytest.raises(ValueError, match="component"):
        get_spectrum("fra6").psd("twist", 1.0)
