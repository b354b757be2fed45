"""Short-wave rail irregularity and the contact-patch filter.

The long-wave spectra of ``limenv.track.spectra`` describe track geometry (wavelengths of
metres to tens of metres). Below about 1 m the running surface itself is rough (rail
roughness, corrugation, wheel out-of-roundness): that is the short-wave component here,
composed with a long-wave spectrum as a sum of independent components (``Scenario``
fields ``irregularity`` + ``short_wave``).

Sato spectrum (Sato Y., "Study on high-frequency vibrations in track operated with
high-speed trains", Quarterly Reports of RTRI 18(3), 1977; reproduced among the
excitation models of Zhai W., Vehicle-Track Coupled Dynamics, Springer 2020):

    S(Omega) = A / Omega^3     [m^2/(rad/m)],  Omega = 2 pi / lambda [rad/m],

A the combined wheel-rail roughness coefficient, 4.15e-8 (smooth wheels and rails) to
5.0e-7 (rough) in m^2 (rad/m)^2 (the literature writes 'm rad'), for wavelengths below
1 m (``longest_wavelength``; above it the long-wave spectrum alone describes the track).
S is the spectrum of each rail's running-surface height, independent between the two
rails, so the components of ``limenv.track.spectra`` get

    vertical  z_v = (z_l + z_r)/2:  S/2,    cross-level  Delta = z_l - z_r:  2 S,

and no lateral part (alignment, gauge 0). Over 0.1-1 m the RMS per rail is
sqrt(A/2 (1/Omega_1^2 - 1/Omega_2^2)) = 0.023 mm (A = 4.15e-8) and 0.079 mm (5.0e-7).

Contact-patch filter: the wheel does not follow the rail surface point by point but its
mean under the contact patch. With the Hertz pressure p(s) ~ sqrt(1 - (s/a)^2) over the
patch of length 2a along the rail, the followed profile is the pressure-weighted mean of
the surface, whose transfer for a harmonic of wavenumber Omega is

    H(Omega) = 2 J1(Omega a) / (Omega a)       (H -> 1 for long waves)

(roughness taken as correlated across the patch width). 2a is about 10-12 mm for the
wheel and rail of docs/CONTACT.md, so H is 0.985 at 0.1 m, 0.69 at 30 mm and has its first
zero at lambda = 2 pi a / 3.83 = 9 mm.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from scipy.special import j1

from limenv.track.spectra import COMPONENTS
from limenv.validation import non_negative, one_of, positive

SATO_A_SMOOTH = 4.15e-8  # Sato coefficient, smooth wheels and rails [m^2 (rad/m)^2]
SATO_A_ROUGH = 5.0e-7  # Sato coefficient, rough wheels and rails [m^2 (rad/m)^2]
CONTACT_PATCH_LENGTH = 0.011  # default 2a along the rail, docs/CONTACT.md 10-12 mm [m]


def _omega(omega) -> np.ndarray:
    w = np.asarray(omega, dtype=float)
    if np.any(~np.isfinite(w)) or np.any(w <= 0.0):
        raise ValueError("omega must be finite and > 0 rad/m")
    return w


@dataclass(frozen=True)
class SatoSpectrum:
    """Sato short-wave spectrum S = A / Omega^3 per rail (see the module docstring)."""

    coefficient: float = SATO_A_SMOOTH  # A [m^2 (rad/m)^2]
    label: str = "sato"
    longest_wavelength: ClassVar[float] = 1.0  # upper end of the short-wave range [m]
    cross_level_definition: ClassVar[str] = "height difference z_left - z_right"

    def __post_init__(self) -> None:
        positive("coefficient", self.coefficient)

    @property
    def name(self) -> str:
        return self.label

    def rail_psd(self, omega) -> np.ndarray:
        """S(Omega) of one rail's surface height [m^2/(rad/m)]."""
        return self.coefficient / _omega(omega) ** 3

    def psd(self, component: str, omega) -> np.ndarray:
        """The component spectra of two independent rails (module docstring); zero for
        wavelengths above ``longest_wavelength``."""
        one_of("component", component, COMPONENTS)
        w = _omega(omega)
        share = {"vertical": 0.5, "cross_level": 2.0}.get(component, 0.0)
        inside = w >= 2.0 * np.pi / self.longest_wavelength
        return np.where(inside, share * self.coefficient / w**3, 0.0)

    def breakpoints(self, component: str) -> tuple[float, ...]:
        return (2.0 * np.pi / self.longest_wavelength,)


_REGISTRY = {
    "sato": lambda: SatoSpectrum(SATO_A_SMOOTH, "sato"),
    "sato_rough": lambda: SatoSpectrum(SATO_A_ROUGH, "sato_rough"),
}
SHORT_WAVE_NAMES = ("none", *_REGISTRY)


def get_short_wave(name: str) -> SatoSpectrum | None:
    """The short-wave spectrum registered as ``name`` (None for 'none')."""
    one_of("short_wave", name, SHORT_WAVE_NAMES)
    return None if name == "none" else _REGISTRY[name]()


def contact_patch_transfer(omega, patch_length: float) -> np.ndarray:
    """H(Omega) = 2 J1(Omega a) / (Omega a), a = patch_length / 2 [m]; 1 for length 0."""
    a = 0.5 * non_negative("patch_length", patch_length)
    x = np.asarray(omega, dtype=float) * a
    safe = np.where(x == 0.0, 1.0, x)
    return np.where(x == 0.0, 1.0, 2.0 * j1(safe) / safe)
