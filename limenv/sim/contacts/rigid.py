"""Rigid wheel-rail contact (paper Eq. 12): the wheelsets follow the track, the wheel loads
and the lateral force come from the primary suspension on them (``wheel_outputs``)."""

from __future__ import annotations

from typing import NamedTuple

from numba.extending import overload

from limenv.numba_compat import is_named
from limenv.sim.contacts.base import ContactModel, no_arrays
from limenv.sim.contacts.roles import (
    contact_apply,
    contact_input,
    contact_outputs,
    contact_update,
)
from limenv.sim.stages.outputs import wheel_outputs
from limenv.vehicle import build_car


class Shared(NamedTuple):
    pass


class Passage(NamedTuple):
    pass


class State(NamedTuple):
    pass


class Scratch(NamedTuple):
    pass


@overload(contact_input, inline="always")
def _input(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0,
           irr_dx):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr,
                 irr_x0, irr_dx):
            pass
        return impl


@overload(contact_apply, inline="always")
def _apply(cs, cp, cst, cw, ws_iface, ubar, fc):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, ws_iface, ubar, fc):
            pass
        return impl


@overload(contact_update, inline="always")
def _update(cs, cp, cst, cw, kin):
    if is_named(cp, Passage):
        return lambda cs, cp, cst, cw, kin: True


@overload(contact_outputs, inline="always")
def _outputs(cs, cp, cst, cw, fk, ws_iface, half_spacing, P_static, row, lay):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, fk, ws_iface, half_spacing, P_static, row, lay):
            wheel_outputs(fk, ws_iface, half_spacing, P_static, row, lay)
        return impl


MODEL = ContactModel(
    name="rigid",
    summary="wheelsets follow the track (paper Eq. 12)",
    car_args=lambda s: (s.vehicle, s.load),
    build_car=build_car,
    Shared=Shared, Passage=Passage, State=State, Scratch=Scratch,
    shared=lambda car: Shared(),
    condense=lambda car, Khat_inv, Q, speed: {},
    state=no_arrays(State), scratch=no_arrays(Scratch),
    wheel_contacts=lambda passage: 0,
)
