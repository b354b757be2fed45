"""Track irregularity power spectral densities (docs/MODEL.md, Track irregularities).

Every spectrum here is one-sided, in the spatial wavenumber Omega [rad/m], and
returns S(Omega) in m^2/(rad/m), so that the mean square of a component over a
wavenumber band is the integral of S over that band. The four components are

``vertical``     vertical profile z_v of the track centre line [m], z up;
``alignment``    lateral alignment y_a of the track centre line [m], y to the left;
``cross_level``  height difference Delta = z_left - z_right between the rails [m];
``gauge``        gauge deviation g = y_left - y_right (widening positive) [m].

They map to the rails (docs/REFERENCE-DATA.md 3.4) as

    z_left  = z_v + Delta/2,   z_right = z_v - Delta/2,
    y_left  = y_a + g/2,       y_right = y_a - g/2.

Cross-level is a height difference for every spectrum returned by ``psd``. The
German spectra define it as an angle theta = Delta / (2 b) (b = half the distance
between the rolling circles); ``GermanSpectrum`` converts with S_Delta = 4 b^2
S_theta and exposes the angle spectrum as ``cross_level_angle_psd``.

Use ``get_spectrum(name)`` with one of ``SPECTRUM_NAMES``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from limenv.validation import integer, one_of, positive

COMPONENTS = ("vertical", "alignment", "cross_level", "gauge")

_CM2 = 1.0e-4  # m^2 per cm^2
_MM2 = 1.0e-6  # m^2 per mm^2


class IrregularitySpectrum(Protocol):
    """What a sample generator needs from a spectrum."""

    name: str
    cross_level_definition: str

    def psd(self, component: str, omega: np.ndarray) -> np.ndarray:
        """One-sided S(Omega) [m^2/(rad/m)] of ``component`` at ``omega`` [rad/m]."""
        ...

    def breakpoints(self, component: str) -> tuple[float, ...]:
        """Wavenumbers [rad/m] where S is not smooth (for quadrature)."""
        ...


def _check_component(component: str) -> str:
    return one_of("component", component, COMPONENTS)


def _omega(omega) -> np.ndarray:
    w = np.asarray(omega, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w <= 0.0):
        raise ValueError("omega must be finite and > 0 rad/m")
    return w


# US FRA, Garg & Dukkipati (1984) (docs/REFERENCE-DATA.md 3.1): class -> (A_v, A_a [cm^2 rad/m],
# Omega_s, Omega_c [rad/m]).
_FRA_TABLE = {
    1: (1.2107, 3.3634, 0.6046, 0.8245),
    2: (1.0181, 1.2107, 0.9308, 0.8245),
    3: (0.6816, 0.4128, 0.8520, 0.8245),
    4: (0.5376, 0.3027, 1.1312, 0.8245),
    5: (0.2095, 0.0762, 0.8209, 0.8245),
    6: (0.0339, 0.0339, 0.4380, 0.8245),
}


@dataclass(frozen=True)
class FraSpectrum:
    """US FRA track class 1-6 (Garg & Dukkipati 1984, k = 0.25).

    S_v = k A_v Wc^2 / (W^2 (W^2 + Wc^2)), S_a the same with A_a,
    S_c = 4 k A_v Wc^2 / ((W^2 + Wc^2)(W^2 + Ws^2)), gauge of the same form as S_c
    (with A_v), all published in cm^2/(rad/m) and converted to m^2/(rad/m) here.
    Cross-level is the height difference between the rails (left minus right),
    gauge the gauge deviation. Nominal validity 1.524 m < wavelength < 304.8 m.
    """

    track_class: int = 6  # FRA track class, 1 (worst) .. 6 (best) [-]
    k: ClassVar[float] = 0.25  # Garg & Dukkipati safety factor [-]
    cross_level_definition: ClassVar[str] = "height difference z_left - z_right"

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        integer("track_class", self.track_class, 1, 6)

    @property
    def name(self) -> str:
        return f"fra{self.track_class}"

    def psd(self, component: str, omega) -> np.ndarray:
        _check_component(component)
        w2 = _omega(omega) ** 2
        a_v, a_a, ws, wc = _FRA_TABLE[self.track_class]
        if component == "vertical":
            s = self.k * a_v * wc**2 / (w2 * (w2 + wc**2))
        elif component == "alignment":
            s = self.k * a_a * wc**2 / (w2 * (w2 + wc**2))
        else:  # cross_level and gauge share the form of S_c
            s = 4.0 * self.k * a_v * wc**2 / ((w2 + wc**2) * (w2 + ws**2))
        return s * _CM2

    def breakpoints(self, component: str) -> tuple[float, ...]:
        return ()


# German spectra, ORE B176 (docs/REFERENCE-DATA.md 3.2): level -> (A_v, A_a, A_g [m rad]).
_GERMAN_TABLE = {
    "low": (4.032e-7, 2.119e-7, 5.32e-8),
    "high": (1.080e-6, 6.125e-7, 1.032e-7),
}


@dataclass(frozen=True)
class GermanSpectrum:
    """German low / high interference spectra (ORE B176).

    S_v = A_v Wc^2 / ((W^2 + Wr^2)(W^2 + Wc^2)), S_a the same with A_a,
    S_g = A_g Wc^2 W^2 / ((W^2 + Wr^2)(W^2 + Wc^2)(W^2 + Ws^2)) in m^2/(rad/m).
    Cross-level is published as an angle theta [rad] with
    S_theta = (A_v / b^2) Wc^2 W^2 / ((W^2 + Wr^2)(W^2 + Wc^2)(W^2 + Ws^2));
    ``psd('cross_level')`` returns the height difference Delta = 2 b theta
    (z_left - z_right), S_Delta = 4 b^2 S_theta, so it does not depend on b.
    """

    level: str = "low"  # 'low' or 'high' interference [-]
    omega_c: ClassVar[float] = 0.8246  # [rad/m]
    omega_r: ClassVar[float] = 0.0206  # [rad/m]
    omega_s: ClassVar[float] = 0.4380  # [rad/m]
    rolling_half_distance: ClassVar[float] = 0.75  # b of ORE B176 [m]
    cross_level_definition: ClassVar[str] = (
        "published as angle theta = (z_left - z_right)/(2 b), b = 0.75 m; "
        "used as the height difference 2 b theta"
    )

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        one_of("level", self.level, tuple(_GERMAN_TABLE))

    @property
    def name(self) -> str:
        return f"german_{self.level}"

    def _base(self, w2: np.ndarray) -> np.ndarray:
        return self.omega_c**2 / ((w2 + self.omega_r**2) * (w2 + self.omega_c**2))

    def cross_level_angle_psd(self, omega) -> np.ndarray:
        """S_theta(Omega) of the cross-level angle [rad^2/(rad/m)]."""
        w2 = _omega(omega) ** 2
        a_v = _GERMAN_TABLE[self.level][0]
        b = self.rolling_half_distance
        return (a_v / b**2) * self._base(w2) * w2 / (w2 + self.omega_s**2)

    def psd(self, component: str, omega) -> np.ndarray:
        _check_component(component)
        w2 = _omega(omega) ** 2
        a_v, a_a, a_g = _GERMAN_TABLE[self.level]
        if component == "vertical":
            return a_v * self._base(w2)
        if component == "alignment":
            return a_a * self._base(w2)
        if component == "cross_level":
            return 4.0 * self.rolling_half_distance**2 * self.cross_level_angle_psd(omega)
        return a_g * self._base(w2) * w2 / (w2 + self.omega_s**2)

    def breakpoints(self, component: str) -> tuple[float, ...]:
        return ()


# Chinese ballastless track, TB/T 3352-2014 (docs/REFERENCE-DATA.md 3.3): S(f) = A / f^k with f in
# 1/m and S in mm^2/(1/m); component -> ((A, k) per segment, breakpoints f [1/m]).
_CHINA_TABLE = {
    "vertical": (
        ((1.0544e-5, 3.3891), (3.5588e-3, 1.9271), (1.9784e-2, 1.3643), (3.9488e-4, 3.4516)),
        (0.0187, 0.0474, 0.1533),
    ),
    "alignment": (
        ((3.9513e-3, 1.8670), (1.1047e-2, 1.5354), (7.5633e-4, 2.8171)),
        (0.0450, 0.1234),
    ),
    "cross_level": (
        ((3.6148e-3, 1.7278), (4.3685e-2, 1.0461), (4.5867e-3, 2.0939)),
        (0.0258, 0.1163),
    ),
    "gauge": (
        ((5.4978e-2, 0.8282), (5.0701e-3, 1.9037), (1.8778e-4, 4.5948)),
        (0.1090, 0.2938),
    ),
}


@dataclass(frozen=True)
class ChinaBallastlessSpectrum:
    """Chinese ballastless-track spectrum, TB/T 3352-2014 (piecewise power law).

    S(f) = A_i / f^k_i [mm^2/(1/m)] on segment i of the spatial frequency f = W/(2 pi)
    [1/m]; converted with S(W) = S(f) / (2 pi) and mm^2 -> m^2. The standard covers
    wavelengths 2-200 m; outside them the end segments' power laws are extended.
    Cross-level is the height difference z_left - z_right, gauge the gauge deviation.
    """

    name: ClassVar[str] = "china_ballastless"
    cross_level_definition: ClassVar[str] = "height difference z_left - z_right"

    def segments(self, component: str) -> tuple[tuple[tuple[float, float], ...], tuple[float, ...]]:
        """((A, k) per segment, breakpoints f [1/m]) of ``component`` as published."""
        return _CHINA_TABLE[_check_component(component)]

    def psd(self, component: str, omega) -> np.ndarray:
        coeffs, f_break = self.segments(component)
        f = _omega(omega) / (2.0 * math.pi)
        seg = np.searchsorted(np.asarray(f_break), f, side="right")
        a = np.asarray([c[0] for c in coeffs])[seg]
        k = np.asarray([c[1] for c in coeffs])[seg]
        return a / f**k / (2.0 * math.pi) * _MM2

    def breakpoints(self, component: str) -> tuple[float, ...]:
        return tuple(2.0 * math.pi * f for f in self.segments(component)[1])


@dataclass(frozen=True)
class NoIrregularity:
    """A perfect track: S = 0 for every component."""

    name: ClassVar[str] = "none"
    cross_level_definition: ClassVar[str] = "height difference z_left - z_right"

    def psd(self, component: str, omega) -> np.ndarray:
        _check_component(component)
        return np.zeros_like(_omega(omega))

    def breakpoints(self, component: str) -> tuple[float, ...]:
        return ()


_REGISTRY = {
    **{f"fra{c}": (lambda c=c: FraSpectrum(c)) for c in _FRA_TABLE},
    "german_low": lambda: GermanSpectrum("low"),
    "german_high": lambda: GermanSpectrum("high"),
    "china_ballastless": ChinaBallastlessSpectrum,
    "none": NoIrregularity,
}
SPECTRUM_NAMES = tuple(_REGISTRY)


def get_spectrum(name: str) -> IrregularitySpectrum:
    """The spectrum registered as ``name`` (one of ``SPECTRUM_NAMES``)."""
    return _REGISTRY[one_of("spectrum", name, SPECTRUM_NAMES)]()


def check_band(band) -> tuple[float, float]:
    """Validate a wavelength band (lambda_min, lambda_max) [m]; returns it as floats."""
    try:
        lo, hi = (float(v) for v in band)
    except (TypeError, ValueError):
        raise ValueError(f"band must be two wavelengths (min, max) in m, got {band!r}") from None
    positive("band[0] (shortest wavelength, m)", lo)
    positive("band[1] (longest wavelength, m)", hi)
    if hi <= lo:
        raise ValueError(f"band must have band[0] < band[1] (wavelengths in m), got {band!r}")
    return lo, hi


def band_rms(spectrum: IrregularitySpectrum, component: str, band=(1.0, 80.0)) -> float:
    """sqrt of the integral of S over the wavelength ``band`` (lambda_min, lambda_max) [m].

    This is the RMS [m] that a sample of ``component`` over that band has.
    """
    lo, hi = check_band(band)
    w_lo, w_hi = 2.0 * math.pi / hi, 2.0 * math.pi / lo
    cuts = [w for w in spectrum.breakpoints(component) if w_lo < w < w_hi]
    edges = [w_lo, *cuts, w_hi]
    from scipy.integrate import quad  # here: a slow import, seldom used

    total = 0.0
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        total += quad(lambda w: float(spectrum.psd(component, w)), a, b, limit=200,
                      epsabs=0.0, epsrel=1e-10)[0]
    return math.sqrt(total)
