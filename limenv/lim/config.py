"""LIM normal-force configuration (paper Eq. 1, Sec. 3.1; docs/MODEL.md "Electromagnetic force")."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from limenv import validation as v

LAWS = ("paper", "inverse_square")
# Gauss-Legendre points per direction for the smooth inverse-square density: its nearest pole
# lies g_e0 + (min gap) >= 13 mm away from gaps that vary by a few mm, so 8 points are exact
# to rounding (tested against a fine quadrature).
_N_GAUSS = 8


@dataclass(frozen=True)
class LimConfig:
    """Linear induction motor under one bogie and its reaction plate on the deck.

    The normal force is the integral of a force density over the motor footprint
    (paper Eqs. 1-3), scaled so that the level motor at the design gap gives the design
    force (docs/MODEL.md decision: the paper's 31.96 kN equals f(10 mm) x width, not x area).
    """

    design_gap: float = 0.010  # Z0, static mechanical gap [m] (paper Sec. 3.1)
    design_force: float = 31.96e3  # F0, attraction at Z0, level, rated current [N] (paper Sec. 3.1)
    motor_length: float = 2.4  # footprint along x [m] (paper Sec. 3.1)
    motor_width: float = 0.36  # footprint along y [m] (paper Sec. 3.1)
    # Paper Eq. 1: f(Z) = c2 Z^2 + c1 Z + c0, Z in mm, f in kN/m^2 (only its shape is used).
    fit_c2: float = 0.3408  # [kN/m^2/mm^2]
    fit_c1: float = -9.5308  # [kN/m^2/mm]
    fit_c0: float = 150.02  # [kN/m^2]
    valid_gap_min: float = 0.006  # lower end of the fit range; density held below it [m]
    valid_gap_max: float = 0.014  # upper end (fit vertex 13.98 mm); density held above it [m]
    min_clearance: float = 0.003  # mechanical gap at or below which the motor collides [m]
    law: str = "paper"  # 'paper' (Eq. 1 fit) or 'inverse_square' (F0 (g_e0/(g_e0+Z-Z0))^2)
    effective_gap: float = 0.020  # g_e0 of the inverse-square law [m] (docs/REFERENCE-DATA.md §5)

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        v.positive("design_gap", self.design_gap)
        v.positive("design_force", self.design_force)
        v.positive("motor_length", self.motor_length)
        v.positive("motor_width", self.motor_width)
        v.positive("fit_c2", self.fit_c2)
        v.in_range("fit_c1", self.fit_c1, -math.inf, math.inf)
        v.in_range("fit_c0", self.fit_c0, -math.inf, math.inf)
        v.positive("valid_gap_min", self.valid_gap_min)
        v.in_range("valid_gap_max", self.valid_gap_max, self.valid_gap_min, 1.0, lo_open=True)
        v.in_range("design_gap", self.design_gap, self.valid_gap_min, self.valid_gap_max)
        v.in_range("min_clearance", self.min_clearance, 0.0, self.design_gap, hi_open=True)
        v.one_of("law", self.law, LAWS)
        v.positive("effective_gap", self.effective_gap)
        if self.law == "paper" and self._fit_mm(self.valid_gap_max * 1e3) <= 0.0:
            raise ValueError("fit_c0, fit_c1, fit_c2 must give a positive density over the valid range")

    def _fit_mm(self, gap_mm: float) -> float:
        return self.fit_c2 * gap_mm**2 + self.fit_c1 * gap_mm + self.fit_c0

    @property
    def area(self) -> float:
        """Motor footprint area [m^2]."""
        return self.motor_length * self.motor_width

    def density_coefficients(self) -> tuple[float, float, float]:
        """(c0, c1, c2) of the scaled density c2 g^2 + c1 g + c0 [N/m^2] with g the gap in metres.

        Eq. 1 converted to SI (Z_mm = 1000 g, kN -> N) and scaled by F0 / (A f(Z0)).
        """
        k = self.design_force / (self.area * self._fit_mm(self.design_gap * 1e3))  # [N/m^2 per fit unit]
        return self.fit_c0 * k, self.fit_c1 * 1e3 * k, self.fit_c2 * 1e6 * k

    def kernel_params(self) -> np.ndarray:
        """Parameters of :func:`limenv.lim.lim_force` as a float64 array.

        Layout: [law (0 paper, 1 inverse_square), Z0, length, width, c0, c1, c2,
        gap_min, gap_max, min_clearance, F0, g_e0, n_gauss, n_gauss nodes on [-1, 1],
        n_gauss weights].
        """
        c0, c1, c2 = self.density_coefficients()
        nodes, weights = np.polynomial.legendre.leggauss(_N_GAUSS)
        head = [float(LAWS.index(self.law)), self.design_gap, self.motor_length, self.motor_width,
                c0, c1, c2, self.valid_gap_min, self.valid_gap_max, self.min_clearance,
                self.design_force, self.effective_gap, float(_N_GAUSS)]
        return np.concatenate([np.asarray(head, dtype=np.float64), nodes, weights])
