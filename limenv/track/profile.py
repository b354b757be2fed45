"""Measured rail irregularity profiles loaded from CSV.

File format (UTF-8 text, comma separated; a leading byte-order mark, as spreadsheet
programs write it, is ignored):

* Lines whose first non-blank character is ``#`` are comments; blank lines are skipped.
* The first other line is the header. It names exactly five columns, in any order:
  ``x``, ``z_left``, ``z_right``, ``y_left``, ``y_right``, each followed by its unit
  suffix ``_m`` (metres) or ``_mm`` (millimetres), e.g.

      x_m,z_left_mm,z_right_mm,y_left_mm,y_right_mm

* Every further line holds five finite numbers. x (the track coordinate, the same as
  the simulation's x) must be strictly increasing, with at least 4 points.
* Deviations follow the simulator axes: z up, y to the LEFT of the running direction
  (+x); left/right as seen facing +x.

Values and x-derivatives come from a not-a-knot cubic spline through the points; the
profile is defined on [x[0], x[-1]] only and evaluating outside raises ValueError.

A profile is used as it is: its wavelength content is the measured one. ``band_filtered``
keeps only the wavelengths inside a band (an ideal, zero-phase band-pass, as the spectral
samples are band-limited), on request.
"""

from __future__ import annotations

import csv
import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import fft as sfft

from limenv.track.rails import (
    RailDeviations,
    check_deriv,
    check_grid,
    wheelset_table_from_centre,
)

PROFILE_COLUMNS = ("x", "z_left", "z_right", "y_left", "y_right")
_UNIT_SCALE = {"m": 1.0, "mm": 1.0e-3}  # to metres
_MIN_POINTS = 4
_FILTER_POINTS_PER_SHORTEST_WAVELENGTH = 16  # grid of the band filter [-]


@dataclass(frozen=True, eq=False)
class MeasuredProfile:
    """Rail deviations measured at points ``x`` [m]; load with ``load_profile_csv``.

    ``deviations`` (4, n) [m] are rows z_left, z_right, y_left, y_right.
    """

    x: np.ndarray  # (n,) strictly increasing [m]
    deviations: np.ndarray  # (4, n) [m]
    source: str = ""  # where it came from, for messages

    def __post_init__(self) -> None:
        self.validate()
        from scipy.interpolate import CubicSpline  # here: a slow import, seldom used

        object.__setattr__(self, "_spline", CubicSpline(self.x, self.deviations, axis=1))

    def validate(self) -> None:
        x, d = np.asarray(self.x), np.asarray(self.deviations)
        if x.ndim != 1 or x.size < _MIN_POINTS:
            raise ValueError(f"{self._where()}: need at least {_MIN_POINTS} points, got {x.size}")
        if d.shape != (4, x.size):
            raise ValueError(f"{self._where()}: deviations must have shape (4, {x.size}), "
                             f"got {d.shape}")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(d))):
            raise ValueError(f"{self._where()}: values must be finite")
        steps = np.diff(x)
        if np.any(steps <= 0.0):
            i = int(np.argmax(steps <= 0.0))
            raise ValueError(f"{self._where()}: x must be strictly increasing; point {i + 1} "
                             f"(from 0) has x = {float(x[i + 1]):g} m after "
                             f"{float(x[i]):g} m")

    def __repr__(self) -> str:
        return (f"MeasuredProfile({self.source or 'in memory'!r}, x in [{self.x_start:g}, "
                f"{self.x_end:g}] m, {np.asarray(self.x).size} points)")

    def _where(self) -> str:
        return f"profile {self.source}" if self.source else "profile"

    @property
    def name(self) -> str:
        """The file name of the source (or 'profile' when built in memory)."""
        return os.path.basename(self.source) if self.source else "profile"

    @property
    def content_hash(self) -> str:
        """SHA-256 (hex) of the data in metres: x, then the four deviation rows, as
        little-endian float64. Identifies the profile whatever its file's formatting."""
        cached = self.__dict__.get("_content_hash")
        if cached is None:
            h = hashlib.sha256()
            h.update(np.ascontiguousarray(self.x, dtype="<f8").tobytes())
            h.update(np.ascontiguousarray(self.deviations, dtype="<f8").tobytes())
            cached = h.hexdigest()
            object.__setattr__(self, "_content_hash", cached)
        return cached

    def band_filtered(self, band) -> MeasuredProfile:
        """The profile with only the wavelengths in ``band`` = (lambda_min, lambda_max) [m].

        The profile is resampled on a uniform grid over [x[0], x[-1]] (16 points per
        lambda_min, at least as fine as the data's mean spacing), extended evenly at both
        ends (so that the periodic extension has no jump) and every cosine term of its
        DCT-II whose wavenumber pi k / length lies outside [2 pi / lambda_max,
        2 pi / lambda_min] is removed: an ideal zero-phase band-pass, the counterpart of a
        spectral sample's band limits.
        """
        from limenv.track.spectra import check_band

        lam_min, lam_max = check_band(band)
        length = self.x_end - self.x_start
        mean_step = length / (self.x.size - 1)
        n = int(math.ceil(length / min(lam_min / _FILTER_POINTS_PER_SHORTEST_WAVELENGTH,
                                        mean_step))) + 1
        x = np.linspace(self.x_start, self.x_end, n)
        dx = length / (n - 1)
        values = self._spline(x)
        coef = sfft.dct(values, type=2, axis=1, norm="ortho")
        # DCT-II term k is cos(pi k (i + 1/2) / n): wavenumber pi k / (n dx)
        wavenumber = math.pi * np.arange(n) / (n * dx)
        outside = (wavenumber < 2.0 * math.pi / lam_max) | (wavenumber > 2.0 * math.pi / lam_min)
        coef[:, outside] = 0.0
        filtered = sfft.idct(coef, type=2, axis=1, norm="ortho")
        label = f"{self.source or 'profile'} (band {lam_min:g}-{lam_max:g} m)"
        return MeasuredProfile(x, filtered, label)

    @property
    def x_start(self) -> float:
        return float(self.x[0])

    @property
    def x_end(self) -> float:
        return float(self.x[-1])

    def check_coverage(self, x_start: float, x_end: float) -> None:
        """Raise ValueError unless the profile covers [x_start, x_end] [m]."""
        if not x_end > x_start:
            raise ValueError(f"x_end must be > x_start, got [{x_start!r}, {x_end!r}]")
        self._check_inside(x_start, x_end, "the run")

    def _check_inside(self, lo: float, hi: float, what: str) -> None:
        if lo < self.x_start or hi > self.x_end:
            raise ValueError(
                f"{self._where()} covers x in [{self.x_start:g}, {self.x_end:g}] m, shorter than "
                f"{what} [{lo:g}, {hi:g}] m"
            )

    def rails(self, x, deriv: int = 0) -> RailDeviations:
        """Rail deviations (or their ``deriv``-th x-derivative, deriv 0..2) at ``x`` [m]."""
        deriv = check_deriv(deriv)
        x = np.asarray(x, dtype=float)
        if x.size:
            if not np.all(np.isfinite(x)):
                raise ValueError("x must be finite")
            self._check_inside(float(x.min()), float(x.max()), "the requested x")
        return RailDeviations(*self._spline(x, nu=deriv))

    def wheelset_table(self, x0: float, dx: float, n: int, half_spacing: float) -> np.ndarray:
        """(n, 3, 3) table at x0 + i dx for the solver (same layout as the spectral sample).

        Axis 1: 0 lateral (y_left + y_right)/2 [m], 1 roll (z_left - z_right)/(2 half_spacing)
        [rad], 2 vertical (z_left + z_right)/2 [m]; axis 2: value, d/dx, d2/dx2.
        """
        x = check_grid(x0, dx, n, half_spacing)
        return self.wheelset_table_at(x, half_spacing)

    def wheelset_table_at(self, x: np.ndarray, half_spacing: float) -> np.ndarray:
        """The (len(x), 3, 3) table of ``wheelset_table`` at arbitrary points ``x`` [m]."""
        x = np.asarray(x, dtype=float)
        if x.size:
            self._check_inside(float(x.min()), float(x.max()), "the table")
        r = np.stack([self._spline(x, nu=p) for p in range(3)], axis=1)  # (4, 3, n)
        z_l, z_r, y_l, y_r = r
        return wheelset_table_from_centre(0.5 * (y_l + y_r), z_l - z_r, 0.5 * (z_l + z_r),
                                          float(half_spacing))


def _parse_header(names: list[str], where: str) -> dict[str, tuple[int, float]]:
    expected = ", ".join(f"{c}_m|{c}_mm" for c in PROFILE_COLUMNS)
    found: dict[str, tuple[int, float]] = {}
    for i, raw in enumerate(names):
        name = raw.strip()
        base, _, unit = name.rpartition("_")
        if base not in PROFILE_COLUMNS or unit not in _UNIT_SCALE:
            raise ValueError(f"{where}: unknown header column {name!r}; expected the columns "
                             f"{expected} (unit suffix _m or _mm)")
        if base in found:
            raise ValueError(f"{where}: column {base!r} appears more than once in the header")
        found[base] = (i, _UNIT_SCALE[unit])
    missing = [c for c in PROFILE_COLUMNS if c not in found]
    if missing:
        raise ValueError(f"{where}: header lacks column(s) {', '.join(missing)}; expected "
                         f"{expected}")
    return found


def write_profile_csv(path, profile: MeasuredProfile, comments=(), digits: int = 6) -> Path:
    """Write ``profile`` in the format above (x in m, deviations in mm with ``digits``
    decimals, i.e. 10^-digits mm resolution); ``comments`` become ``#`` lines first."""
    path = Path(path)
    lines = [f"# {c}" for c in comments]
    lines.append("x_m,z_left_mm,z_right_mm,y_left_mm,y_right_mm")
    mm = np.asarray(profile.deviations) * 1e3
    lines += [repr(float(xi)) + "," + ",".join(f"{d:.{int(digits)}f}" for d in col)
              for xi, col in zip(np.asarray(profile.x), mm.T, strict=True)]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def load_profile_csv(path, x_start: float | None = None,
                     x_end: float | None = None) -> MeasuredProfile:
    """Load a measured profile (format in the module docstring).

    If ``x_start`` and ``x_end`` [m] are given, also check that the profile covers them.
    Raises ValueError naming the file and line for any malformed content.
    """
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")  # drops a leading byte-order mark
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"cannot read profile {where}: {exc}") from None
    columns = None
    rows: list[list[float]] = []
    last_line, last_x_text = 0, ""  # the previous data line and its x as written
    for lineno, record in enumerate(csv.reader(text.splitlines()), start=1):
        if not record or not "".join(record).strip() or record[0].lstrip().startswith("#"):
            continue
        if columns is None:
            columns = _parse_header(record, where)
            continue
        if len(record) != len(PROFILE_COLUMNS):
            raise ValueError(f"{where}, line {lineno}: expected {len(PROFILE_COLUMNS)} values, "
                             f"got {len(record)}")
        values = []
        for name in PROFILE_COLUMNS:
            col, scale = columns[name]
            try:
                v = float(record[col])
            except ValueError:
                raise ValueError(f"{where}, line {lineno}: {name} value {record[col]!r} is not "
                                 "a number") from None
            if not math.isfinite(v):
                raise ValueError(f"{where}, line {lineno}: {name} value {record[col]!r} is not "
                                 "finite")
            values.append(v * scale)
        if rows and values[0] <= rows[-1][0]:
            raise ValueError(f"{where}, line {lineno}: x must be strictly increasing, got "
                             f"x = {record[columns['x'][0]].strip()} after "
                             f"{last_x_text} (line {last_line})")
        rows.append(values)
        last_line, last_x_text = lineno, record[columns["x"][0]].strip()
    if columns is None:
        raise ValueError(f"{where}: no header line found (empty file?)")
    data = np.array(rows, dtype=float).reshape(-1, len(PROFILE_COLUMNS)).T
    profile = MeasuredProfile(data[0], np.ascontiguousarray(data[1:]), where)
    if (x_start is None) != (x_end is None):
        raise ValueError("give both x_start and x_end, or neither")
    if x_start is not None:
        profile.check_coverage(float(x_start), float(x_end))
    return profile
