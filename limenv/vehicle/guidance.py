"""Guidance forces on a wheelset from its wheel-rail contacts (creep, gravity, flange).

Wheelset coordinates relative to the track: lateral ``y`` (left, +y), yaw ``psi`` (about z
up); speed ``V``; nominal rolling radius ``r0``; contact points ``b`` either side of the
centre. The contact functions of ``limenv.vehicle.wheel_profile`` give ``dr = r_L - r_R``
and the contact angles ``delta_L, delta_R``. Creepages of the left (L) and right (R)
wheel (Garg and Dukkipati 1984, Sec. 5; Wickens 1965), the wheelset's spin speed being the
free-rolling one so that the common part of the longitudinal creepages vanishes::

    nu_x,L = -b psi'/V - dr / (2 r0),      nu_x,R = +b psi'/V + dr / (2 r0)
    nu_y   = y'/V - psi                    (both wheels)
    phi_L  = psi'/V - sin(delta_L) / r0,   phi_R  = psi'/V + sin(delta_R) / r0

(' the time derivative). Each wheel's saturated Kalker forces (``limenv.vehicle.creep``)
act in its contact plane, taken as the track's plane for their lateral components (small
contact angles). The normal force of a wheel of vertical load ``P`` has the lateral
component ``-P tan(delta_L)`` (left wheel) and ``+P tan(delta_R)`` (right): their sum
against ``y`` is the gravitational stiffness. A flange touches its rail beyond the
flangeway clearance (one-sided lateral spring). On the wheelset::

    F_y = F_y,L + F_y,R - P_L tan(delta_L) + P_R tan(delta_R) + F_flange(y)
    M_z = b (F_x,R - F_x,L) + M_z,L + M_z,R

The lateral velocity of the contact points from the wheelset's roll (``r0 dphi/dy y'``, 2 %
of ``y'`` for a 1:20 cone), the gravitational yaw moment (of order ``W b lambda psi``,
0.05 % of the primary yaw stiffness) and the spin of the wheelset about its axle relative to
free rolling are neglected, as in the linear models cited.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numba import njit

from limenv import validation as v
from limenv.vehicle.creep import CreepCoefficients, creep_coefficients, creep_forces, flange_force
from limenv.vehicle.geometry_cache import cached_contact_geometry
from limenv.vehicle.wheel_profile import (
    ContactGeometry,
    RailProfile,
    WheelProfile,
    contact_functions,
)


@dataclass(frozen=True)
class CreepContact:
    """Data of the tangential wheel-rail contact (docs/CONTACT.md defaults; the paper has none)."""

    profile: WheelProfile = field(default_factory=WheelProfile)  # conical 1:20
    rail: RailProfile = field(default_factory=RailProfile)  # CHN60 crown 300 mm, 1:40
    half_spacing: float = 0.7465  # b: gauge 1435 mm + rail head, half [m] (docs/CONTACT.md)
    friction: float = 0.3  # mu, dry rail (docs/CONTACT.md)
    modulus: float = 206e9  # E of wheel and rail steel [Pa]
    poisson: float = 0.28  # of steel; shear modulus E / (2 (1 + nu)) = 80.5 GPa
    flangeway_clearance: float = 0.009  # (1435 - 1353 - 2 x 32) / 2 mm (docs/CONTACT.md) [m]
    flange_stiffness: float = 1e8  # lateral rail stiffness at flange contact [N/m] (docs/CONTACT.md)
    table_half_width: float = 0.015  # contact functions tabulated over +-this [m]
    table_points: int = 301

    def __post_init__(self) -> None:
        if not isinstance(self.profile, WheelProfile):
            raise TypeError(f"profile must be a WheelProfile, got {type(self.profile).__name__}")
        if not isinstance(self.rail, RailProfile):
            raise TypeError(f"rail must be a RailProfile, got {type(self.rail).__name__}")
        v.in_range("half_spacing", self.half_spacing, 0.3, 1.5)
        v.in_range("friction", self.friction, 0.0, 1.0, lo_open=True)
        v.positive("modulus", self.modulus)
        v.in_range("poisson", self.poisson, 0.0, 0.5, hi_open=True)
        v.in_range("flangeway_clearance", self.flangeway_clearance, 0.0, 0.03)
        v.non_negative("flange_stiffness", self.flange_stiffness)
        v.in_range("table_half_width", self.table_half_width, self.flangeway_clearance, 0.05,
                   lo_open=True)
        v.integer("table_points", self.table_points, 5)

    def geometry(self, wheel_radius: float) -> ContactGeometry:
        """The contact functions of this profile pair at the nominal rolling radius
        (tabulated once per contact and radius: a car is built for every passage speed)."""
        return _geometry(self, float(wheel_radius))

    def coefficients(self, load: float, geometry: ContactGeometry) -> CreepCoefficients:
        """Kalker's coefficients at the centred contact under ``load`` [N]: the Hertz
        curvature sums are 1/(2 r0) along x and (1/R_rail + k_wheel)/2 across."""
        across = 0.5 * (geometry.rail_curvature + geometry.wheel_curvature)
        if across <= 0.0:
            raise ValueError("the tread must be flatter across than the rail crown "
                             f"(wheel curvature {geometry.wheel_curvature!r} 1/m against rail "
                             f"{geometry.rail_curvature!r} 1/m)")
        return creep_coefficients(load, 0.5 / geometry.wheel_radius, across, self.modulus,
                                  self.poisson)


@lru_cache(maxsize=16)
def _geometry(contact: CreepContact, wheel_radius: float) -> ContactGeometry:
    n = contact.table_points + (1 - contact.table_points % 2)
    return cached_contact_geometry(contact.profile, contact.rail, wheel_radius,
                                   contact.half_spacing, contact.table_half_width, n)


@dataclass(frozen=True)
class GuidanceModel:
    """Arrays of the guidance forces for a set of wheelsets (``wheelset_guidance``)."""

    geometry: ContactGeometry
    coefficients: np.ndarray  # (n_ws, 2, 4) f11, f22, f23, f33 per wheel at ``loads``
    loads: np.ndarray  # (n_ws, 2) vertical wheel loads P_L, P_R [N]
    friction: float
    flangeway_clearance: float
    flange_stiffness: float

    @property
    def n_wheelsets(self) -> int:
        return self.loads.shape[0]


def guidance_model(contact: CreepContact, wheel_radius: float, loads) -> GuidanceModel:
    """Tabulate the geometry and evaluate Kalker's coefficients of each wheel at its load."""
    loads = np.atleast_2d(np.asarray(loads, dtype=float))
    if loads.ndim != 2 or loads.shape[1] != 2 or not np.all(loads > 0.0):
        raise ValueError(f"loads must be (n_wheelsets, 2) positive wheel loads, got {loads!r}")
    geo = contact.geometry(wheel_radius)
    ref = contact.coefficients(float(loads.mean()), geo)
    coef = np.stack([[ref.at(p) for p in row] for row in loads])
    return GuidanceModel(geometry=geo, coefficients=coef, loads=loads,
                         friction=contact.friction,
                         flangeway_clearance=contact.flangeway_clearance,
                         flange_stiffness=contact.flange_stiffness)


@njit(cache=True)
def wheelset_guidance(y, psi, y_rate, psi_rate, speed, r0, b, load_l, load_r, coef_l, coef_r,
                      friction, clearance, flange_k, y0, dy, table):
    """Lateral force ``F_y``, yaw moment ``M_z`` on a wheelset and the lateral forces
    ``Q_L, Q_R`` of the rails on its wheels (module docstring) on straight track.
    ``coef_l, coef_r``: (f11, f22, f23, f33) of each wheel at the loads ``load_l, load_r``."""
    return wheelset_guidance_curved(y, psi, y_rate, psi_rate, speed, r0, b, load_l, load_r,
                                    coef_l, coef_r, friction, clearance, flange_k, y0, dy,
                                    table, 0.0)


@njit(cache=True)
def wheelset_guidance_curved(y, psi, y_rate, psi_rate, speed, r0, b, load_l, load_r, coef_l,
                             coef_r, friction, clearance, flange_k, y0, dy, table, kappa):
    """``wheelset_guidance`` on track of curvature ``kappa`` [1/m] (positive to the left),
    in the track-following frame (``psi`` relative to the local tangent, ``psi_rate`` in the
    frame): the wheelset's yaw rate relative to the rails is ``psi_rate + V kappa``, which
    adds ``-b kappa`` to the left wheel's longitudinal creepage, ``+b kappa`` to the right
    one's and ``kappa`` to both spins (limenv.sim.curve). Pure rolling, ``nu_x = 0``, then
    needs ``dr = -2 r0 b kappa``: the offset ``y = -r0 b kappa / lambda`` towards the outer
    rail. With ``kappa = 0`` the same numbers as on straight track, bit for bit."""
    dr, d_l, d_r, _ = contact_functions(y, y0, dy, table)
    nx_l = -b * psi_rate / speed - 0.5 * dr / r0 - b * kappa
    ny = y_rate / speed - psi
    sp_l = psi_rate / speed + kappa - math.sin(d_l) / r0
    sp_r = psi_rate / speed + kappa + math.sin(d_r) / r0
    fx_l, fy_l, mz_l = creep_forces(nx_l, ny, sp_l, coef_l[0], coef_l[1], coef_l[2],
                                    coef_l[3], friction * load_l / math.cos(d_l))
    fx_r, fy_r, mz_r = creep_forces(-nx_l, ny, sp_r, coef_r[0], coef_r[1], coef_r[2],
                                    coef_r[3], friction * load_r / math.cos(d_r))
    flange = flange_force(y, clearance, flange_k)
    q_l = fy_l - load_l * math.tan(d_l) + (flange if y > 0.0 else 0.0)
    q_r = fy_r + load_r * math.tan(d_r) + (flange if y < 0.0 else 0.0)
    return q_l + q_r, b * (fx_r - fx_l) + mz_l + mz_r, q_l, q_r


def linear_guidance(model: GuidanceModel, speed: float, wheelset: int = 0):
    """Kalker's linear law about the centred state: (C, K) 2 x 2 on (y, psi) with
    ``(F_y, M_z) = -C (y', psi') - K (y, psi)`` (no saturation, no flange)."""
    speed = v.positive("speed", speed)
    geo = model.geometry
    r0, b, d0 = geo.wheel_radius, geo.half_spacing, geo.contact_angle
    ddr, dd_l, dd_r, _ = geo.derivative_at_centre()
    (f11l, f22l, f23l, f33l), (f11r, f22r, f23r, f33r) = model.coefficients[wheelset]
    pl, pr = model.loads[wheelset]
    c, c2 = math.cos(d0), math.cos(d0) ** 2
    C = np.array([[f22l + f22r, f23l + f23r],
                  [-(f23l + f23r), b * b * (f11l + f11r) + f33l + f33r]]) / speed
    K = np.array([[(pl * dd_l - pr * dd_r) / c2 - c * (f23l * dd_l - f23r * dd_r) / r0,
                   -(f22l + f22r)],
                  [b * (f11l + f11r) * ddr / (2.0 * r0) - c * (f33l * dd_l - f33r * dd_r) / r0,
                   f23l + f23r]])
    return C, K


def tangent_guidance(model: GuidanceModel, speed: float, wheelset: int = 0,
                     step: float = 1e-7):
    """(C, K) of ``linear_guidance``'s form from central differences of the full law
    (``wheelset_guidance``, saturation included) about the centred state."""
    speed = v.positive("speed", speed)
    geo = model.geometry
    args = (geo.wheel_radius, geo.half_spacing, *model.loads[wheelset],
            model.coefficients[wheelset, 0], model.coefficients[wheelset, 1], model.friction,
            model.flangeway_clearance, model.flange_stiffness, geo.y0, geo.dy, geo.table)
    J = np.zeros((2, 4))
    for k, h in enumerate((step, step, step * speed, step * speed)):
        dx = np.zeros(4)
        dx[k] = h
        fp = wheelset_guidance(*dx, speed, *args)[:2]
        fm = wheelset_guidance(*(-dx), speed, *args)[:2]
        J[:, k] = (np.array(fp) - np.array(fm)) / (2.0 * h)
    return -J[:, 2:], -J[:, :2]
