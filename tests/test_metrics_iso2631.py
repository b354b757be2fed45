"""ISO 2631-1 / EN 12299 weighted RMS against the analog formula and the published table."""

import numpy as np
import pytest

from limenv.metrics import iso2631_weighted_rms, iso2631_weighting_response

DT = 1.0e-3  # [s]
DURATION = 10.0  # [s]; test frequencies are multiples of 0.1 Hz -> integer cycles


def sine(amplitude, frequency):
    t = np.arange(int(round(DURATION / DT))) * DT
    return amplitude * np.sin(2 * np.pi * frequency * t)


def analog(f, f3, f4, q4, step=None):
    """|H| written directly from ISO 2631-1 Annex A (f1 = 0.4 Hz, f2 = 100 Hz)."""
    s = 2j * np.pi * f
    w1, w2, w3, w4 = 2 * np.pi * np.array([0.4, 100.0, f3, f4])
    h = 1 / (1 + np.sqrt(2) * w1 / s + (w1 / s) ** 2)
    h = h / (1 + np.sqrt(2) * s / w2 + (s / w2) ** 2)
    h = h * (1 + s / w3) / (1 + s / (q4 * w4) + (s / w4) ** 2)
    if step is not None:
        f5, q5, f6, q6, k = step
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        h = h * k * (1 + s / (q5 * w5) + (s / w5) ** 2) / (1 + s / (q6 * w6) + (s / w6) ** 2)
    return abs(h)


ANALOG = {
    "Wk": lambda f: analog(f, 12.5, 12.5, 0.63, (2.37, 0.91, 3.35, 0.91, (2.37 / 3.35) ** 2)),
    "Wd": lambda f: analog(f, 2.0, 2.0, 0.63),
    "Wb": lambda f: analog(f, 16.0, 16.0, 0.63, (2.5, 0.8, 4.0, 0.8, 0.4)),
}


@pytest.mark.parametrize("weighting", ["Wk", "Wd", "Wb"])
@pytest.mark.parametrize("frequency", [0.5, 1.0, 2.0, 4.0, 6.3, 12.5, 31.5, 80.0])
def test_sinusoid_gain_equals_the_analog_response(weighting, frequency):
    x = sine(1.3, frequency)
    ratio = iso2631_weighted_rms(x, DT, weighting) / np.sqrt(np.mean(x**2))
    assert ratio == pytest.approx(ANALOG[weighting](frequency), rel=1e-6)


# ISO 2631-1:1997 Table 3 weighting factors (x1000), at the exact one-third-octave
# band centres 10^(n/10) Hz; the table rounds to three digits.
TABLE = {
    "Wk": {-3: 418, 0: 482, 3: 531, 6: 967, 7: 1039, 8: 1054, 9: 1036, 10: 988,
           12: 768, 15: 405, 18: 186, 20: 88.7},
    "Wd": {-3: 853, 0: 1011, 3: 890, 6: 512, 9: 253, 12: 125, 15: 63.2, 18: 29.5,
           20: 14.1},
}


@pytest.mark.parametrize("weighting", ["Wk", "Wd"])
def test_response_matches_the_published_table(weighting):
    bands = np.array(sorted(TABLE[weighting]))
    f = 10.0 ** (bands / 10)
    expected = np.array([TABLE[weighting][b] for b in bands]) / 1000
    np.testing.assert_allclose(abs(iso2631_weighting_response(f, weighting)), expected,
                               rtol=0.015)


def test_wk_peak_and_wd_plateau():
    f = np.linspace(0.5, 80.0, 20000)
    wk = abs(iso2631_weighting_response(f, "Wk"))
    assert 1.04 < wk.max() < 1.06
    assert 5.0 < f[wk.argmax()] < 8.0
    assert abs(iso2631_weighting_response(1.0, "Wd")) == pytest.approx(1.0, abs=0.02)
    assert abs(iso2631_weighting_response(4.0, "Wd")) == pytest.approx(0.5, abs=0.02)


def test_wb_plateaus():
    # EN 12299 Wb: gain K = 0.4 below the step, K (f6/f5)^2 = 1.024 above it
    assert abs(iso2631_weighting_response(1.0, "Wb")) == pytest.approx(0.4, rel=0.03)
    assert abs(iso2631_weighting_response(8.0, "Wb")) == pytest.approx(1.024, rel=0.04)


def test_two_tones_add_in_mean_square():
    x = sine(0.5, 2.0) + sine(0.8, 7.0)
    expected = np.sqrt((0.5 * ANALOG["Wk"](2.0)) ** 2 / 2 + (0.8 * ANALOG["Wk"](7.0)) ** 2 / 2)
    assert iso2631_weighted_rms(x, DT, "Wk") == pytest.approx(expected, rel=1e-6)


def test_mean_is_removed_and_batches_work():
    x = np.stack([sine(1.0, 5.0) + 3.0, sine(1.0, 5.0)])
    a_w = iso2631_weighted_rms(x, DT, "Wk")
    assert a_w.shape == (2,)
    assert a_w[0] == pytest.approx(a_w[1], rel=1e-9)


@pytest.mark.parametrize("kwargs, name", [
    (dict(acc=np.ones(100), dt=-1e-3), "dt"),
    (dict(acc=np.ones(100), dt=0.0), "dt"),
    (dict(acc=[], dt=1e-3), "acc"),
    (dict(acc=np.ones(100), dt=1e-3, weighting="Wz"), "weighting"),
])
def test_bad_input_names_the_parameter(kwargs, name):
    with pytest.raises(ValueError, match=name):
        iso2631_weighted_rms(**kwargs)
