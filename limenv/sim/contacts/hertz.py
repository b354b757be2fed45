"""Elastic wheel-rail contact (``contact="hertz"``): free wheelsets on Hertz springs over a
rail mass under each wheel (``limenv.vehicle.hertz_car``), the contact forces iterated in
the step by Newton steps per wheelset (``limenv.sim.stages.contact``)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit
from numba.extending import overload

from limenv.numba_compat import is_named
from limenv.sim.contacts.base import ContactModel, free_wheelset_dofs, wheelset_blocks
from limenv.sim.contacts.roles import (
    contact_apply,
    contact_input,
    contact_outputs,
    contact_update,
)
from limenv.sim.stages.contact import apply_contact_forces, contact_forces
from limenv.sim.stages.contact import contact_input as rail_under_wheels
from limenv.sim.stages.outputs import contact_wheel_outputs, free_wheelset_outputs
from limenv.vehicle.hertz_car import build_hertz_car


class Shared(NamedTuple):
    G: float  # Hertz constant [m/N^(2/3)]
    tol: float  # contact force tolerance relative to the static wheel load
    dofs: np.ndarray  # (n_ws, 4) int64 wheelset z, roll, rail left z, right z in the car DOF


class Passage(NamedTuple):
    rows: np.ndarray  # (B, nc, nf) wheel minus rail displacement of each contact
    KB: np.ndarray  # (B, nc, nf) Khat_inv n
    QKB: np.ndarray  # (B, nc, ni) Q Khat_inv n
    S: np.ndarray  # (B, nc/2, 2, 2) compliance n_i Khat_inv n_j of a wheelset's contacts
    P0: np.ndarray  # (B, nc/2, 2) static wheel loads [N]
    kH: np.ndarray  # (B, nc/2, 2) Hertz tangent at the static load in the matrices [N/m]
    d0: np.ndarray  # (B, nc/2, 2) static compression G P0^(2/3) [m]


class State(NamedTuple):
    f: np.ndarray  # (B, n_cars, nc) contact force beyond the linear tangent [N]


class Scratch(NamedTuple):
    r: np.ndarray  # (B, n_cars, nc) rail irregularity under each wheel [m]
    P: np.ndarray  # (B, n_cars, nc) Hertz force of each wheel [N]


def shared(car) -> Shared:
    return Shared(G=float(car.contact.G), tol=float(car.contact.tol),
                  dofs=free_wheelset_dofs(car))


def condense(car, Khat_inv: np.ndarray, Q: np.ndarray, speed: float) -> dict[str, np.ndarray]:
    """The Hertz contacts' constants of one car (module docstring)."""
    rows = np.asarray(car.contact_rows, dtype=float).reshape(-1, Khat_inv.shape[0])
    KB = rows @ Khat_inv  # Khat is symmetric: the rows of Khat_inv n
    P0 = np.asarray(car.static_wheel_loads, dtype=float).reshape(-1, 2)
    return {"rows": rows, "KB": KB, "QKB": KB @ Q.T, "S": wheelset_blocks(KB, rows), "P0": P0,
            "kH": car.contact.tangent_stiffness(P0), "d0": car.contact.compression(P0)}


def state(B: int, n_cars: int, passage) -> State:
    return State(f=np.zeros((B, n_cars, passage.rows.shape[1])))


def scratch(B: int, n_cars: int, passage) -> Scratch:
    nc = passage.rows.shape[1]
    return Scratch(r=np.zeros((B, n_cars, nc)), P=np.zeros((B, n_cars, nc)))


def _input_impl(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr,
                irr_x0, irr_dx):
    rail_under_wheels(xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0, irr_dx,
                      cw.r)


def _apply_impl(cs, cp, cst, cw, ws_iface, ubar, fc):
    apply_contact_forces(cst.f, cp.KB, cp.QKB, ubar, fc)


@njit(cache=True, inline="always")
def vertical_update(cs, cp, cst, cw, u1):
    """The Newton update of the Hertz forces for the car DOF ``u1``; whether it converged
    (the update role here, and the vertical part of other contacts' with the same fields:
    shared ``G``, ``tol``; passage ``rows``, ``S``, ``P0``, ``kH``, ``d0``; state ``f``;
    scratch ``r``, ``P``)."""
    return contact_forces(u1, cp.rows, cw.r, cp.S, cp.P0, cp.kH, cp.d0, cs.G, cst.f,
                          cw.P) <= cs.tol


@njit(cache=True, inline="always")
def vertical_outputs(cs, cw, u, fk, ws_iface, P_static, row, lay):
    """The wheel outputs of wheels on their own contacts and the free wheelsets' motion."""
    contact_wheel_outputs(fk, cw.P, ws_iface, P_static, row, lay)
    free_wheelset_outputs(u, cs.dofs, row, lay)


def _outputs_impl(cs, cp, cst, cw, u, fk, ws_iface, half_spacing, P_static, row, lay):
    vertical_outputs(cs, cw, u, fk, ws_iface, P_static, row, lay)


def share_roles(cls: type, *, input: bool = True, apply: bool = True,
                outputs: bool = True) -> None:
    """Implement this module's input, apply and outputs roles (those not switched off) for
    the passage tuple ``cls`` of another contact whose wheels press on their rails as here:
    its tuples have the fields these roles read (shared ``dofs``; passage ``KB``, ``QKB``;
    state ``f``; scratch ``r``, ``P``)."""

    if input:
        @overload(contact_input, inline="always")
        def _input(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr,
                   irr_x0, irr_dx):
            return _input_impl if is_named(cp, cls) else None

    if apply:
        @overload(contact_apply, inline="always")
        def _apply(cs, cp, cst, cw, ws_iface, ubar, fc):
            return _apply_impl if is_named(cp, cls) else None

    if outputs:
        @overload(contact_outputs, inline="always")
        def _outputs(cs, cp, cst, cw, u, fk, ws_iface, half_spacing, P_static, row, lay):
            return _outputs_impl if is_named(cp, cls) else None


share_roles(Passage)


@overload(contact_update, inline="always")
def _update(cs, cp, cst, cw, kin):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, kin):
            return vertical_update(cs, cp, cst, cw, kin[0])
        return impl


MODEL = ContactModel(
    name="hertz",
    summary="free wheelsets on Hertz springs over rail masses (vertical and roll)",
    car_args=lambda s: (s.vehicle, s.load, s.hertz),
    build_car=build_hertz_car,
    Shared=Shared, Passage=Passage, State=State, Scratch=Scratch,
    shared=shared, condense=condense, state=state, scratch=scratch,
    wheel_contacts=lambda passage: passage.P0.shape[1],
)
