"""Linear wheel-rail contact (``contact="linear"``): the Hertz contact linearised about the
static wheel load, the model of linear control design.

The car is the Hertz car (``limenv.vehicle.hertz_car``: free wheelset vertical and roll
motion, a rail mass on its pad under each wheel), and each wheel presses on its rail through
a constant spring, the Hertz tangent at the static load ``k_H0 = 1.5 P0 / delta0``::

    P = P0 + k_H0 (r - y)

(``r`` the rail irregularity under the wheel, ``y`` the wheel's displacement minus the rail
mass's). ``k_H0`` is in the constant car matrices already, so what remains outside them is
the excitation ``k_H0 r``: known before the step's fixed point, it is set by the input role
and the contact needs no iteration of its own. The spring also pulls: a wheel whose linear
force falls to zero or below keeps its spring (no loss of contact in the model) and is
flagged in ``contact_loss``, where the linearisation has left its range.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from limenv.numba_compat import is_named
from limenv.sim.contacts import hertz
from limenv.sim.contacts.base import ContactModel, free_wheelset_dofs
from limenv.sim.contacts.roles import contact_input, contact_update
from limenv.sim.stages.contact import contact_input as rail_under_wheels
from limenv.vehicle.hertz_car import build_hertz_car


class Shared(NamedTuple):
    dofs: np.ndarray  # (n_ws, 4) int64 wheelset z, roll, rail left z, right z in the car DOF


class Passage(NamedTuple):
    rows: np.ndarray  # (B, nc, nf) wheel minus rail displacement of each contact
    KB: np.ndarray  # (B, nc, nf) Khat_inv n
    QKB: np.ndarray  # (B, nc, ni) Q Khat_inv n
    P0: np.ndarray  # (B, nc/2, 2) static wheel loads [N]
    kH: np.ndarray  # (B, nc/2, 2) the constant contact stiffness k_H0 [N/m]


# State and Scratch: the Hertz contact's (state ``f`` = k_H0 r outside the car matrices, scratch
# ``r`` the rail irregularity under each wheel and ``P`` each wheel's force on its rail)


def condense(car, Khat_inv: np.ndarray, Q: np.ndarray, speed: float) -> dict[str, np.ndarray]:
    """The Hertz contact's constants that the linear contact reads."""
    full = hertz.condense(car, Khat_inv, Q, speed)
    return {k: full[k] for k in Passage._fields}


@njit(cache=True, inline="always")
def excitation(r, kH, f):
    """``f = k_H0 r`` of every wheel (n_cars, nc)."""
    for c in range(f.shape[0]):
        for w in range(f.shape[1] // 2):
            for s in range(2):
                f[c, 2 * w + s] = kH[w, s] * r[c, 2 * w + s]


@njit(cache=True, inline="always")
def wheel_loads(u1, rows, r, P0, kH, P):
    """``P = P0 + k_H0 (r - n.u1)`` of every wheel (n_cars, nc)."""
    nf = u1.shape[1]
    for c in range(P.shape[0]):
        for w in range(P.shape[1] // 2):
            for s in range(2):
                k = 2 * w + s
                y = 0.0
                for i in range(nf):
                    y += rows[k, i] * u1[c, i]
                P[c, k] = P0[w, s] + kH[w, s] * (r[c, k] - y)


hertz.share_roles(Passage, input=False)


@overload(contact_input, inline="always")
def _input(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0,
           irr_dx):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr,
                 irr_x0, irr_dx):
            rail_under_wheels(xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0,
                              irr_dx, cw.r)
            excitation(cw.r, cp.kH, cst.f)
        return impl


@overload(contact_update, inline="always")
def _update(cs, cp, cst, cw, kin):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, kin):
            wheel_loads(kin[0], cp.rows, cw.r, cp.P0, cp.kH, cw.P)
            return True
        return impl


MODEL = ContactModel(
    name="linear",
    summary="the Hertz contact linearised about the static load (constant k_H0)",
    car_args=lambda s: (s.vehicle, s.load, s.hertz),
    build_car=build_hertz_car,
    Shared=Shared, Passage=Passage, State=hertz.State, Scratch=hertz.Scratch,
    shared=lambda car: Shared(dofs=free_wheelset_dofs(car)), condense=condense,
    state=hertz.state, scratch=hertz.scratch,
    wheel_contacts=lambda passage: passage.P0.shape[1],
)
