"""Elastic vertical wheel-rail contact (``contact="hertz"``): Hertz spring and track layer.

Under each wheel the wheel-rail contact is a nonlinear Hertz spring (Zhai's form for a
conical tread)::

    P = (delta / G)^(3/2) for delta > 0, P = 0 otherwise,  G = 4.57 R^-0.149 1e-8 m/N^(2/3)

in series with an equivalent track layer: a rail mass ``Mt`` on a pad spring ``Kt`` and
damper ``Ct`` to the deck point under the wheel. The layer is the one-DOF Rayleigh-Ritz
reduction of the rail as an Euler-Bernoulli beam on the discrete fasteners smeared into a
Winkler foundation (modulus ``k = k_f / spacing``, damping ``c = c_f / spacing``), with the
static deflection shape ``w(x) = w0 exp(-beta|x|)(cos beta x + sin beta x)``,
``beta = (k / 4 EI)^(1/4)``, as the trial function::

    Kt = 2 k / beta   (the exact static point stiffness),
    Mt = 3 m_r / (2 beta),   Ct = 3 c / (2 beta)   (the same integral of w^2)

These are the ``Mt, Kt, Ct`` per wheel of the P2 formula (Jenkins et al. 1974). The wheels
of a bogie (2 m apart, ``beta * 2 m`` about 2.5) are taken as independent layers.
Defaults (docs/CONTACT.md): CHN60 rail (60.64 kg/m, I = 3217 cm^4, E = 206 GPa; GB/T 2585),
fastener 40 MN/m and 50 kN s/m every 0.6 m (metro ballastless track, within the published
20-80 MN/m range), wheel radius 0.365 m. The paper gives no contact data: every value is an
assumption and a field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from limenv import validation as v


def zhai_hertz_constant(wheel_radius: float) -> float:
    """Zhai's Hertz constant of a conical tread, G = 4.57 R^-0.149 1e-8 [m/N^(2/3)]
    (Zhai, Vehicle-track coupled dynamics, 2020; docs/CONTACT.md)."""
    return 4.57e-8 * wheel_radius ** -0.149


@dataclass(frozen=True)
class HertzContact:
    """Data of the elastic wheel-rail contact and of the track layer under each wheel."""

    wheel_radius: float = 0.365  # R, new 730 mm wheel of a LIM metro car [m] (docs/CONTACT.md)
    hertz_constant: float | None = None  # G [m/N^(2/3)]; None: Zhai's conical-tread value at R
    rail_mass: float = 60.64  # m_r, CHN60 rail [kg/m] (GB/T 2585)
    rail_inertia: float = 3217e-8  # I, CHN60 vertical second moment [m^4]
    rail_modulus: float = 206e9  # E of rail steel [Pa]
    fastener_stiffness: float = 40e6  # vertical stiffness per fastener [N/m] (docs/CONTACT.md)
    fastener_damping: float = 50e3  # vertical damping per fastener [N s/m] (docs/CONTACT.md)
    fastener_spacing: float = 0.6  # [m]
    tol: float = 1e-7  # contact fixed-point tolerance, relative to each wheel's static load

    def __post_init__(self) -> None:
        v.in_range("wheel_radius", self.wheel_radius, 0.1, 1.0)
        if self.hertz_constant is not None:
            v.in_range("hertz_constant", self.hertz_constant, 1e-10, 1e-6)
        for name in ("rail_mass", "rail_inertia", "rail_modulus", "fastener_stiffness",
                     "fastener_spacing"):
            v.positive(name, getattr(self, name))
        v.non_negative("fastener_damping", self.fastener_damping)
        v.in_range("tol", self.tol, 0.0, 1e-2, lo_open=True)

    @property
    def G(self) -> float:
        """Hertz constant [m/N^(2/3)]."""
        return (zhai_hertz_constant(self.wheel_radius) if self.hertz_constant is None
                else float(self.hertz_constant))

    @property
    def beta(self) -> float:
        """Wavenumber of the rail on its smeared fasteners, (k / 4 EI)^(1/4) [1/m]."""
        k = self.fastener_stiffness / self.fastener_spacing
        return (k / (4.0 * self.rail_modulus * self.rail_inertia)) ** 0.25

    @property
    def track_stiffness(self) -> float:
        """Kt: point stiffness of the rail on its fasteners, 2 k / beta [N/m]."""
        return 2.0 * self.fastener_stiffness / self.fastener_spacing / self.beta

    @property
    def track_mass(self) -> float:
        """Mt: rail mass moving with the static deflection shape, 3 m_r / (2 beta) [kg]."""
        return 1.5 * self.rail_mass / self.beta

    @property
    def track_damping(self) -> float:
        """Ct: fastener damping over the static deflection shape, 3 c / (2 beta) [N s/m]."""
        return 1.5 * self.fastener_damping / self.fastener_spacing / self.beta

    def layer_receptance(self, omega) -> np.ndarray:
        """Point receptance of the one-DOF track layer, 1 / (Kt + i omega Ct - Mt omega^2)
        [m/N], at the circular frequencies ``omega`` [rad/s]."""
        w = np.asarray(omega, dtype=float)
        return 1.0 / (self.track_stiffness + 1j * w * self.track_damping
                      - self.track_mass * w ** 2)

    def rail_receptance(self, omega) -> np.ndarray:
        """Point receptance of the rail as an infinite Euler-Bernoulli beam on the smeared
        fasteners (a damped Winkler foundation), the model the track layer reduces [m/N].

        ``EI w'''' + s w = F delta(x)`` with ``s = k + i omega c - m_r omega^2`` gives
        ``w(0) / F = 1 / (2 sqrt(2) EI a^3)``, ``a = (s / EI)^(1/4)`` on its principal
        branch (static case ``beta / (2 k)``: Hetenyi, Beams on Elastic Foundation, 1946;
        dynamic: Knothe and Grassie, Vehicle System Dynamics 22, 1993). The discrete
        supports matter only near the pinned-pinned frequency (about 1.4 kHz here).
        """
        w = np.asarray(omega, dtype=float)
        k = self.fastener_stiffness / self.fastener_spacing
        c = self.fastener_damping / self.fastener_spacing
        ei = self.rail_modulus * self.rail_inertia
        a = ((k + 1j * w * c - self.rail_mass * w ** 2) / ei) ** 0.25
        return 1.0 / (2.0 * math.sqrt(2.0) * ei * a ** 3)

    def compression(self, load) -> np.ndarray:
        """Static compression G P^(2/3) of a wheel load P [m]."""
        return self.G * np.asarray(load, dtype=float) ** (2.0 / 3.0)

    def force(self, delta) -> np.ndarray:
        """Hertz force (delta / G)^(3/2), zero without compression [N]."""
        d = np.maximum(np.asarray(delta, dtype=float), 0.0)
        return (d / self.G) ** 1.5

    def tangent_stiffness(self, load) -> np.ndarray:
        """dP/ddelta = 1.5 P / delta at the load P [N/m]."""
        load = np.asarray(load, dtype=float)
        return 1.5 * load / self.compression(load)


def jenkins_p2(static_load: float, joint_angle: float, speed: float, unsprung_mass: float,
               track: HertzContact) -> float:
    """Peak P2 force of a dipped joint (Jenkins et al. 1974; Esveld, Modern Railway Track):
    P2 = P0 + 2 alpha V sqrt(Mu / (Mu + Mt)) [1 - Ct pi / (4 sqrt(Kt (Mu + Mt)))] sqrt(Kt Mu)
    with ``joint_angle`` the total angle 2 alpha [rad] and ``speed`` V [m/s]."""
    mu, mt, kt, ct = unsprung_mass, track.track_mass, track.track_stiffness, track.track_damping
    return (static_load + joint_angle * speed * math.sqrt(mu / (mu + mt))
            * (1.0 - ct * math.pi / (4.0 * math.sqrt(kt * (mu + mt)))) * math.sqrt(kt * mu))
