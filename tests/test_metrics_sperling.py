"""Sperling index: spectral form against closed forms and the classic GB 5599-85 form."""

import numpy as np
import pytest

from limenv.metrics import (
    acceleration_psd,
    sperling_filter_gain,
    sperling_frequency_factor,
    sperling_index,
    sperling_index_sinusoid,
)

DT = 1.0e-3  # [s]
DURATION = 10.0  # [s]; every test frequency below has an integer number of cycles
G = 9.80665  # [m/s^2]


def sine(amplitude, frequency, duration=DURATION, dt=DT):
    t = np.arange(int(round(duration / dt))) * dt
    return amplitude * np.sin(2 * np.pi * frequency * t)


def b_vertical(f):
    """B_z as printed in docs/REFERENCE-DATA.md section 4."""
    return 0.588 * np.sqrt((1.911 * f**2 + (0.25 * f**2) ** 2)
                           / ((1 - 0.277 * f**2) ** 2 + (1.563 * f - 0.0368 * f**3) ** 2))


def test_psd_band_integral_is_the_variance():
    x = sine(0.7, 3.0)
    f, psd = acceleration_psd(x, DT)
    assert np.sum(psd) * (f[1] - f[0]) == pytest.approx(0.7**2 / 2, rel=1e-9)
    noise = np.random.default_rng(1).normal(0.0, 0.3, 20000)
    f, psd = acceleration_psd(noise, DT, segment_duration=2.0)
    assert np.sum(psd) * (f[1] - f[0]) == pytest.approx(0.09, rel=0.03)


@pytest.mark.parametrize("direction, ratio", [("vertical", 1.0), ("lateral", 1.25)])
@pytest.mark.parametrize("frequency", [1.0, 3.0, 8.0, 15.0, 25.0])
def test_spectral_form_of_a_sinusoid(direction, ratio, frequency):
    amplitude = 0.4  # [m/s^2]
    a_cm = 100 * amplitude
    # 2 * B^2 * variance = B^2 * peak^2 (factor 2 of the spectral definition)
    expected = ((ratio * b_vertical(frequency)) ** 2 * a_cm**2) ** 0.15
    w = sperling_index(sine(amplitude, frequency), DT, direction)
    assert w == pytest.approx(expected, rel=2e-3)


@pytest.mark.parametrize("direction", ["vertical", "lateral"])
@pytest.mark.parametrize("frequency", [1.0, 2.0, 4.0, 6.0, 8.0, 10.0])
def test_spectral_and_classic_forms_agree_for_sinusoids(direction, frequency):
    # B is a smooth fit of the piecewise F: within 2.5 % over 1-10 Hz (see module docstring)
    amplitude = 0.3
    spectral = sperling_index(sine(amplitude, frequency), DT, direction)
    classic = sperling_index_sinusoid(amplitude, frequency, direction)
    assert spectral == pytest.approx(classic, rel=0.025)


def test_classic_form_equals_the_g_form():
    # docs/REFERENCE-DATA.md: W = 7.08 (A^3 F / f)^0.1 with A in g equals 0.896 (a^3 F / f)^0.1 in cm/s^2
    a, f = 1.2, 2.0
    expected = 7.08 * ((a / G) ** 3 * (0.325 * f**2) / f) ** 0.1
    assert sperling_index_sinusoid(a, f, "vertical") == pytest.approx(expected, rel=2e-3)


def test_frequency_factor_pieces():
    fz = sperling_frequency_factor([1.0, 5.0, 10.0, 25.0], "vertical")
    np.testing.assert_allclose(fz, [0.325, 0.325 * 25, 4.0, 1.0])
    fy = sperling_frequency_factor([2.0, 5.0, 10.0, 30.0], "lateral")
    np.testing.assert_allclose(fy, [3.2, 20.0, 6.5, 1.0])


def test_filter_gain_lateral_is_1_25_vertical():
    f = np.linspace(0.5, 30.0, 7)
    np.testing.assert_allclose(sperling_filter_gain(f, "vertical"), b_vertical(f))
    np.testing.assert_allclose(sperling_filter_gain(f, "lateral"), 1.25 * b_vertical(f))


def test_index_scales_with_amplitude_to_the_power_0_3():
    x = np.random.default_rng(2).normal(0.0, 0.2, 8000)
    assert sperling_index(2.5 * x, DT) == pytest.approx(2.5**0.3 * sperling_index(x, DT),
                                                        rel=1e-12)


def test_frequencies_outside_the_band_do_not_count():
    # the weighted band power (W^(1/0.15)) of a 40 Hz tone is round-off next to its own power
    assert sperling_index(sine(1.0, 40.0), DT) ** (1 / 0.15) < 1e-12 * 100.0**2
    inside = sperling_index(sine(0.3, 4.0), DT)
    both = sperling_index(sine(0.3, 4.0) + sine(1.0, 40.0), DT)
    assert both == pytest.approx(inside, rel=1e-6)


def test_two_tones_add_in_the_power_sum():
    a1, f1, a2, f2 = 0.2, 2.0, 0.1, 9.0
    w = sperling_index(sine(a1, f1) + sine(a2, f2), DT)
    expected = ((100 * a1 * b_vertical(f1)) ** 2 + (100 * a2 * b_vertical(f2)) ** 2) ** 0.15
    assert w == pytest.approx(expected, rel=2e-3)


def test_batch_over_leading_axes():
    x = np.stack([sine(0.2, 2.0), sine(0.4, 5.0)])
    w = sperling_index(x, DT)
    assert w.shape == (2,)
    assert w[1] == pytest.approx(sperling_index(x[1], DT), rel=1e-12)


def test_welch_segments_give_the_same_sinusoid_value():
    w_whole = sperling_index(sine(0.3, 5.0), DT)
    w_welch = sperling_index(sine(0.3, 5.0), DT, segment_duration=2.0)
    assert w_welch == pytest.approx(w_whole, rel=5e-3)


@pytest.mark.parametrize("kwargs, name", [
    (dict(acc=np.zeros(5000), dt=-1e-3), "dt"),
    (dict(acc=np.zeros(0), dt=1e-3), "acc"),
    (dict(acc=np.zeros(5000), dt=1e-3, direction="longitudinal"), "direction"),
    (dict(acc=np.zeros(500), dt=1e-3), "acc"),
    (dict(acc=np.zeros(5000), dt=0.02), "dt"),
    (dict(acc=np.full(5000, np.nan), dt=1e-3), "acc"),
    (dict(acc=np.zeros(5000), dt=1e-3, segment_duration=-1.0), "segment_duration"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        sperling_index(**kwargs)


def test_classic_form_bad_input():
    with pytest.raises(ValueError, match="frequency"):
        sperling_index_sinusoid(1.0, 0.2)
    with pytest.raises(ValueError, match="amplitude"):
        sperling_index_sinusoid(-1.0, 2.0)
    with pytest.raises(ValueError, match="direction"):
        sperling_frequency_factor(2.0, "up")
