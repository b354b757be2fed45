"""Tangential wheel-rail contact: Hertz ellipse, Kalker's linear creep law, saturation.

Normal contact (Hertz; Johnson, Contact Mechanics, 1985, Sec. 4.2): two bodies of the same
steel touching with the relative curvature sums ``A`` (along x, the rolling direction) and
``B`` (along y) press on an ellipse with semi-axes ``a`` along x and ``b`` along y. With the
major semi-axis along the direction of the smaller sum, eccentricity ``e`` and the complete
elliptic integrals ``K(e), E(e)``::

    B / A = [E(e) / (1 - e^2) - K(e)] / [K(e) - E(e)]        (A < B; swap otherwise)
    a_major^3 = 3 N (K - E) / (2 pi E* A e^2),   a_minor = a_major sqrt(1 - e^2)
    compression = p0 a_minor K(e) / E*,  p0 = 3 N / (2 pi a b),  1/E* = 2 (1 - nu^2) / E

Tangential contact (Kalker's linear theory; Kalker, Three-dimensional elastic bodies in
rolling contact, 1990, Table E.3; reproduced in Garg and Dukkipati, Dynamics of Railway
Vehicle Systems, 1984, and Iwnicki, Handbook of Railway Vehicle Dynamics, 2006). With the
creepages ``nu_x, nu_y`` and the spin ``phi`` [1/m] (wheel relative to rail, divided by
the speed) the forces on the wheel in the contact plane are::

    F_x = -f11 nu_x,   F_y = -f22 nu_y - f23 phi,   M_z = f23 nu_y - f33 phi
    f11 = G a b C11,  f22 = G a b C22,  f23 = G (a b)^(3/2) C23,  f33 = G (a b)^2 C33

with ``G`` the shear modulus and ``C_ij(a/b, nu)`` Kalker's coefficients, interpolated
linearly in ``a/b`` and quadratically in Poisson's ratio between his columns 0, 0.25, 0.5.
Since ``a, b`` grow as ``N^(1/3)``, the coefficients scale with the normal load as
``(N/N0)^(2/3)`` (f11, f22), ``N/N0`` (f23) and ``(N/N0)^(4/3)`` (f33).

Saturation (Shen, Hedrick and Elkins, 1983): with the linear force magnitude
``F = sqrt(F_x^2 + F_y^2)`` and ``beta = F / (mu N)`` the saturated magnitude is
``mu N (beta - beta^2/3 + beta^3/27)`` for ``beta <= 3`` and ``mu N`` beyond; both force
components and the spin moment are scaled by the same ratio.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from scipy.special import ellipe, ellipk

from limenv import validation as v

# Kalker (1990), Table E.3: C11, C22, C23, C33 for Poisson's ratio 0, 0.25, 0.5 (columns).
# KALKER_G is g = a/b for the first ten rows (a <= b) and b/a for the last nine (a > b), so
# the rows run from a/b = 0.1 through 1 to a/b = 10.
KALKER_G = np.array([0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0,
                     0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2, 0.1])
KALKER_NU = np.array([0.0, 0.25, 0.5])
KALKER_C11 = np.array([
    [2.51, 3.31, 4.85], [2.59, 3.37, 4.81], [2.68, 3.44, 4.80], [2.78, 3.53, 4.82],
    [2.88, 3.62, 4.83], [2.98, 3.72, 4.91], [3.09, 3.81, 4.97], [3.19, 3.91, 5.05],
    [3.29, 4.01, 5.12], [3.40, 4.12, 5.20], [3.51, 4.22, 5.30], [3.65, 4.36, 5.42],
    [3.82, 4.54, 5.58], [4.06, 4.78, 5.80], [4.37, 5.10, 6.11], [4.84, 5.57, 6.57],
    [5.57, 6.34, 7.34], [6.96, 7.78, 8.82], [10.7, 11.7, 12.9]])
KALKER_C22 = np.array([
    [2.51, 2.52, 2.53], [2.59, 2.63, 2.66], [2.68, 2.75, 2.81], [2.78, 2.88, 2.98],
    [2.88, 3.01, 3.14], [2.98, 3.14, 3.31], [3.09, 3.28, 3.48], [3.19, 3.41, 3.65],
    [3.29, 3.54, 3.82], [3.40, 3.67, 3.98], [3.51, 3.81, 4.16], [3.65, 3.99, 4.39],
    [3.82, 4.21, 4.67], [4.06, 4.50, 5.04], [4.37, 4.90, 5.56], [4.84, 5.48, 6.31],
    [5.57, 6.40, 7.51], [6.96, 8.14, 9.79], [10.7, 12.8, 16.0]])
KALKER_C23 = np.array([
    [0.334, 0.473, 0.731], [0.483, 0.603, 0.809], [0.607, 0.715, 0.889],
    [0.720, 0.823, 0.977], [0.827, 0.929, 1.07], [0.930, 1.03, 1.18], [1.03, 1.14, 1.29],
    [1.13, 1.25, 1.40], [1.23, 1.36, 1.51], [1.33, 1.47, 1.63], [1.44, 1.59, 1.77],
    [1.58, 1.75, 1.94], [1.76, 1.95, 2.18], [2.01, 2.23, 2.50], [2.35, 2.62, 2.96],
    [2.88, 3.24, 3.70], [3.79, 4.32, 5.01], [5.72, 6.63, 7.89], [12.2, 14.6, 18.0]])
KALKER_C33 = np.array([
    [6.42, 8.28, 11.7], [3.46, 4.27, 5.66], [2.49, 2.96, 3.72], [2.02, 2.32, 2.77],
    [1.74, 1.93, 2.22], [1.56, 1.68, 1.86], [1.43, 1.50, 1.60], [1.34, 1.37, 1.42],
    [1.27, 1.27, 1.27], [1.21, 1.19, 1.16], [1.16, 1.11, 1.06], [1.10, 1.04, 0.954],
    [1.05, 0.965, 0.852], [1.01, 0.892, 0.751], [0.958, 0.819, 0.650],
    [0.912, 0.747, 0.549], [0.868, 0.674, 0.446], [0.828, 0.601, 0.341],
    [0.795, 0.526, 0.228]])


def _kalker_ratio_axis() -> np.ndarray:
    """a/b of each table row (ascending): g for the first ten rows, 1/g for the rest."""
    return np.concatenate([KALKER_G[:10], 1.0 / KALKER_G[10:]])


def kalker_coefficients(ratio: float, poisson: float) -> tuple[float, float, float, float]:
    """Kalker's (C11, C22, C23, C33) at the semi-axis ratio ``ratio`` = a/b (a along the
    rolling direction) and Poisson's ratio ``poisson``: linear in a/b between the table's
    rows (0.1 <= a/b <= 10), quadratic (Lagrange) in Poisson's ratio over its columns."""
    ratio = v.in_range("ratio", ratio, 0.1, 10.0)
    poisson = v.in_range("poisson", poisson, 0.0, 0.5)
    axis = _kalker_ratio_axis()
    n0, n1, n2 = KALKER_NU
    weights = np.array([(poisson - n1) * (poisson - n2) / ((n0 - n1) * (n0 - n2)),
                        (poisson - n0) * (poisson - n2) / ((n1 - n0) * (n1 - n2)),
                        (poisson - n0) * (poisson - n1) / ((n2 - n0) * (n2 - n1))])
    out = []
    for table in (KALKER_C11, KALKER_C22, KALKER_C23, KALKER_C33):
        column = table @ weights
        out.append(float(np.interp(ratio, axis, column)))
    return tuple(out)


@dataclass(frozen=True)
class HertzEllipse:
    """Contact ellipse of a normal load: semi-axes along x (rolling) and y, peak pressure,
    compression (approach of distant points)."""

    semi_axis_x: float  # a [m]
    semi_axis_y: float  # b [m]
    peak_pressure: float  # p0 [Pa]
    compression: float  # [m]

    @property
    def ratio(self) -> float:
        """a / b."""
        return self.semi_axis_x / self.semi_axis_y


def hertz_ellipse(load: float, curvature_x: float, curvature_y: float, modulus: float = 206e9,
                  poisson: float = 0.28) -> HertzEllipse:
    """Hertz's contact ellipse (module docstring) under the normal ``load`` [N] for the
    relative curvature sums ``curvature_x = A`` and ``curvature_y = B`` [1/m] (half the sum
    of the principal curvatures of both bodies along x and y) of two bodies of the same
    ``modulus`` [Pa] and ``poisson`` ratio."""
    load = v.positive("load", load)
    A = v.positive("curvature_x", curvature_x)
    B = v.positive("curvature_y", curvature_y)
    modulus = v.positive("modulus", modulus)
    poisson = v.in_range("poisson", poisson, 0.0, 0.5, hi_open=True)
    e_star = modulus / (2.0 * (1.0 - poisson ** 2))
    small, large = min(A, B), max(A, B)
    if large / small - 1.0 < 1e-9:  # circle: a^3 = 3 N R / (4 E*), R = 1 / (2 A)
        a_major = (3.0 * load / (8.0 * small * e_star)) ** (1.0 / 3.0)
        a_minor = a_major
        k_e = 0.5 * math.pi
    else:
        def mismatch(m):  # m = e^2
            K, E = ellipk(m), ellipe(m)
            return (E / (1.0 - m) - K) / (K - E) - large / small

        from scipy.optimize import brentq  # here: a slow import

        m = brentq(mismatch, 1e-12, 1.0 - 1e-15, xtol=1e-15, rtol=1e-13)
        K, E = ellipk(m), ellipe(m)
        a_major = (3.0 * load * (K - E) / (2.0 * math.pi * e_star * small * m)) ** (1.0 / 3.0)
        a_minor = a_major * math.sqrt(1.0 - m)
        k_e = K
    p0 = 3.0 * load / (2.0 * math.pi * a_major * a_minor)
    ax, ay = (a_major, a_minor) if A <= B else (a_minor, a_major)
    return HertzEllipse(semi_axis_x=ax, semi_axis_y=ay, peak_pressure=p0,
                        compression=p0 * a_minor * k_e / e_star)


@dataclass(frozen=True)
class CreepCoefficients:
    """Kalker's f11, f22, f23, f33 of one contact at the normal load ``load``."""

    load: float  # N0 [N]
    f11: float  # longitudinal [N]
    f22: float  # lateral [N]
    f23: float  # lateral/spin [N m]
    f33: float  # spin [N m^2]
    ellipse: HertzEllipse

    def at(self, load: float) -> np.ndarray:
        """(f11, f22, f23, f33) at another normal load (module docstring's scaling)."""
        s = v.non_negative("load", load) / self.load
        return np.array([self.f11 * s ** (2.0 / 3.0), self.f22 * s ** (2.0 / 3.0),
                         self.f23 * s, self.f33 * s ** (4.0 / 3.0)])


def creep_coefficients(load: float, curvature_x: float, curvature_y: float,
                       modulus: float = 206e9, poisson: float = 0.28) -> CreepCoefficients:
    """Kalker's linear creep coefficients from the Hertz ellipse of ``load``."""
    ell = hertz_ellipse(load, curvature_x, curvature_y, modulus, poisson)
    c11, c22, c23, c33 = kalker_coefficients(ell.ratio, poisson)
    shear = modulus / (2.0 * (1.0 + poisson))
    ab = ell.semi_axis_x * ell.semi_axis_y
    return CreepCoefficients(load=float(load), f11=shear * ab * c11, f22=shear * ab * c22,
                             f23=shear * ab ** 1.5 * c23, f33=shear * ab ** 2 * c33,
                             ellipse=ell)


@njit(cache=True)
def saturation_ratio(force: float, limit: float) -> float:
    """Shen-Hedrick-Elkins ratio saturated / linear force magnitude for the linear magnitude
    ``force`` and the friction limit ``limit = mu N`` (module docstring); 1 at zero force,
    0 without a normal load."""
    if limit <= 0.0:
        return 0.0
    beta = force / limit
    if beta <= 1e-12:
        return 1.0
    if beta >= 3.0:
        return 1.0 / beta
    return 1.0 - beta / 3.0 + beta * beta / 27.0


@njit(cache=True)
def creep_forces(nu_x, nu_y, spin, f11, f22, f23, f33, limit):
    """Saturated creep forces on the wheel (F_x, F_y, M_z) from the creepages ``nu_x,
    nu_y``, the ``spin`` [1/m], Kalker's coefficients at the current normal load and the
    friction limit ``limit = mu N`` [N] (module docstring)."""
    fx = -f11 * nu_x
    fy = -f22 * nu_y - f23 * spin
    mz = f23 * nu_y - f33 * spin
    ratio = saturation_ratio(math.sqrt(fx * fx + fy * fy), limit)
    return ratio * fx, ratio * fy, ratio * mz


@njit(cache=True)
def flange_force(y, clearance, stiffness):
    """Lateral force [N] of a flange on its rail: a one-sided spring ``-stiffness (|y| -
    clearance) sign(y)`` beyond the flangeway ``clearance``, zero inside it."""
    if y > clearance:
        return -stiffness * (y - clearance)
    if y < -clearance:
        return -stiffness * (y + clearance)
    return 0.0
