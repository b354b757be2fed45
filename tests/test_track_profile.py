"""Measured irregularity profiles from CSV (limenv.track.profile)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from limenv.track import load_profile_csv

HALF_SPACING = 0.7175  # [m]


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def smooth_profile(x):
    """Closed-form rail deviations [m] (rows z_left, z_right, y_left, y_right)."""
    k = 2 * math.pi / np.array([[20.0], [27.0], [33.0], [41.0]])
    amp = np.array([[2e-3], [1.5e-3], [1e-3], [0.8e-3]])
    return amp * np.sin(k * x + np.array([[0.1], [0.7], [1.3], [2.1]])), amp, k


def test_round_trip_mm_and_columns_in_any_order(tmp_path):
    x = np.linspace(0.0, 30.0, 61)
    rows, _, _ = smooth_profile(x)
    lines = ["# measured on the test track", "y_right_mm,x_m,z_left_mm,y_left_m,z_right_mm"]
    lines += [f"{d[3] * 1e3:.17g},{xi:.17g},{d[0] * 1e3:.17g},{d[2]:.17g},{d[1] * 1e3:.17g}"
              for xi, d in zip(x, rows.T, strict=True)]
    profile = load_profile_csv(write(tmp_path / "p.csv", "\n".join(lines) + "\n"))
    np.testing.assert_allclose(profile.x, x, rtol=0, atol=1e-15)
    np.testing.assert_allclose(np.stack(profile.rails(x)), rows, rtol=0, atol=1e-15)


def test_x_in_millimetres(tmp_path):
    text = "x_mm,z_left_m,z_right_m,y_left_m,y_right_m\n" + "".join(
        f"{1000 * i},{i},0,0,0\n" for i in range(5))
    profile = load_profile_csv(write(tmp_path / "p.csv", text))
    np.testing.assert_allclose(profile.x, np.arange(5.0))
    assert float(profile.rails(2.5).z_left) == pytest.approx(2.5)


def test_spline_derivatives_match_closed_form(tmp_path):
    x = np.arange(0.0, 100.0 + 1e-9, 0.1)
    rows, amp, k = smooth_profile(x)
    path = tmp_path / "p.csv"
    np.savetxt(path, np.vstack([x, rows * 1e3]).T, delimiter=",",
               header="x_m,z_left_mm,z_right_mm,y_left_mm,y_right_mm", comments="")
    profile = load_profile_csv(path, 0.0, 100.0)
    xq = np.linspace(5.0, 95.0, 173)
    phase = k * xq + np.array([[0.1], [0.7], [1.3], [2.1]])
    # Interpolating cubic spline, h = 0.1 m: errors about (5/384) h^4, h^3/24 and h^2/12 times
    # amp k^4 for the value, first and second derivative (2.5e-11, 8e-10, 1.6e-8 m here).
    np.testing.assert_allclose(np.stack(profile.rails(xq)), amp * np.sin(phase), atol=5e-11)
    np.testing.assert_allclose(np.stack(profile.rails(xq, 1)), amp * k * np.cos(phase),
                               atol=2e-9)
    np.testing.assert_allclose(np.stack(profile.rails(xq, 2)), -amp * k**2 * np.sin(phase),
                               atol=4e-8)


def test_wheelset_table_consistent_with_rails(tmp_path):
    x = np.arange(0.0, 120.0 + 1e-9, 0.25)
    rows, _, _ = smooth_profile(x)
    path = tmp_path / "p.csv"
    np.savetxt(path, np.vstack([x, rows]).T, delimiter=",",
               header="x_m,z_left_m,z_right_m,y_left_m,y_right_m", comments="")
    profile = load_profile_csv(path)
    table = profile.wheelset_table(3.0, 0.05, 2000, HALF_SPACING)
    xq = 3.0 + 0.05 * np.arange(2000)
    for p in range(3):
        r = profile.rails(xq, p)
        np.testing.assert_allclose(table[:, 0, p], 0.5 * (r.y_left + r.y_right), atol=1e-15)
        np.testing.assert_allclose(table[:, 1, p], (r.z_left - r.z_right) / (2 * HALF_SPACING),
                                   atol=1e-15)
        np.testing.assert_allclose(table[:, 2, p], 0.5 * (r.z_left + r.z_right), atol=1e-15)
    with pytest.raises(ValueError, match="shorter than the table"):
        profile.wheelset_table(100.0, 0.05, 1000, HALF_SPACING)


HEADER = "x_m,z_left_mm,z_right_mm,y_left_mm,y_right_mm\n"
GOOD_ROWS = "".join(f"{i},0.1,0.2,0.3,0.4\n" for i in range(6))


@pytest.mark.parametrize(("text", "message"), [
    ("", "no header"),
    ("# only a comment\n", "no header"),
    ("x_m,z_left_mm,z_right_mm,y_left_mm\n" + "0,1,2,3\n" * 5, r"lacks column\(s\) y_right"),
    ("x_m,z_left_mm,z_right_mm,y_left_mm,y_right_cm\n" + GOOD_ROWS, "unknown header column 'y_right_cm'"),
    ("x_m,z_left_mm,z_right_mm,y_left_mm,y_right_mm,twist_mm\n" + GOOD_ROWS, "unknown header column"),
    ("x_m,z_left_mm,z_left_m,y_left_mm,y_right_mm\n" + GOOD_ROWS, "more than once"),
    ("0,1,2,3,4\n" + GOOD_ROWS, "unknown header column '0'"),
    (HEADER + GOOD_ROWS + "6,0.1,abc,0.3,0.4\n", r"line 8: z_right value 'abc' is not a number"),
    (HEADER + GOOD_ROWS + "6,0.1,nan,0.3,0.4\n", "line 8: z_right value 'nan' is not finite"),
    (HEADER + GOOD_ROWS + "6,0.1,0.2,0.3\n", "line 8: expected 5 values, got 4"),
    (HEADER + "0,0,0,0,0\n1,0,0,0,0\n3,0,0,0,0\n2,0,0,0,0\n4,0,0,0,0\n", "strictly increasing"),
    (HEADER + "0,0,0,0,0\n1,0,0,0,0\n1,0,0,0,0\n2,0,0,0,0\n", "strictly increasing"),
    (HEADER + "0,0,0,0,0\n1,0,0,0,0\n2,0,0,0,0\n", "at least 4 points"),
])
def test_malformed_csv_raises_clear_error(tmp_path, text, message):
    path = write(tmp_path / "bad.csv", text)
    with pytest.raises(ValueError, match=message) as info:
        load_profile_csv(path)
    assert "bad.csv" in str(info.value)


def test_missing_file_and_short_profile(tmp_path):
    with pytest.raises(ValueError, match="cannot read profile"):
        load_profile_csv(tmp_path / "absent.csv")
    path = write(tmp_path / "p.csv", HEADER + GOOD_ROWS)
    with pytest.raises(ValueError, match=r"covers x in \[0, 5\] m, shorter than the run \[0, 10\]"):
        load_profile_csv(path, 0.0, 10.0)
    profile = load_profile_csv(path, 1.0, 4.0)
    with pytest.raises(ValueError, match="shorter than the run"):
        profile.check_coverage(-1.0, 4.0)
    with pytest.raises(ValueError, match="shorter than the requested x"):
        profile.rails(np.array([1.0, 5.5]))
