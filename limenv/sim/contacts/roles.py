"""The roles of a wheel-rail contact in the compiled step, one fixed signature each.

A contact model (one module of ``limenv.sim.contacts``) has four named tuples, each
distinct to it: ``Shared`` (scalars and tables of the batch), ``Passage`` (per-passage
constants, leading axis ``B``), ``State`` (what a step rewrites and a reset zeroes, leading
``B``) and ``Scratch`` (per-step work arrays, leading ``B``). The step hands each role the
shared tuple and the passage's rows of the other three (``limenv.numba_compat.row_view``,
borrowed views) as ``cs, cp, cst, cw``. A module implements every role for its own
``Passage`` type with ``numba.extending.overload``; the step is compiled for the types it
is given, so each contact gets a step of its own and a contact that does nothing in a role
costs nothing there.

===================  =========================================================================
role                 what it does
===================  =========================================================================
``contact_input``    before the fixed point: the track under each wheel (rail irregularity)
``contact_apply``    in the fixed point, after the LIM forces: add the contact forces of the
                     current iterate to the car DOF ``ubar`` and interface forces ``fc``
``contact_update``   in the fixed point, after the LIM forces: new contact forces for the car
                     DOF ``u1`` and interface motion; returns whether they converged
``contact_outputs``  after the step: wheel loads, lateral forces, Q/P, dP/P into the row
===================  =========================================================================

Arguments beyond ``cs, cp, cst, cw``:

- ``contact_input(..., xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0,
  irr_dx)``: front axle position [m], speed [m/s], car and interface offsets, wheelset
  interface indices (y, roll, z), the contact half spacing [m] and the irregularity table.
- ``contact_apply(..., ws_iface, ubar, fc)``.
- ``contact_update(..., kin)`` with ``kin = (u1, u, ud, w1, gq, wc, onb, rslope, v, a1,
  ws_iface, kappa)``: the iterate's car DOF, the previous step's DOF and velocities, the
  interface displacements, ``G q`` and its slope, the track input, the on-bridge flags, the
  irregularity slopes, the speed, Newmark's ``a1``, the wheelset interface indices and the
  track curvature at each wheelset (n_cars, n_ws; zero on straight track,
  ``limenv.sim.curve``).
- ``contact_outputs(..., u, fk, ws_iface, half_spacing, P_static, row, lay)``: the car DOF
  and the interface forces of the accepted step, the static wheel loads, the output row
  and its ``Layout``.

A role writes into an array of a tuple through a name of its own or by passing it on
(``f = cst.f; f[i] = x``), never as ``cst.f[i] = x`` (``limenv.numba_compat.row_view``).
"""

from __future__ import annotations

_ONLY_COMPILED = "the contact roles are called from compiled code only"


def contact_input(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr,
                  irr_x0, irr_dx):
    raise NotImplementedError(_ONLY_COMPILED)


def contact_apply(cs, cp, cst, cw, ws_iface, ubar, fc):
    raise NotImplementedError(_ONLY_COMPILED)


def contact_update(cs, cp, cst, cw, kin):
    raise NotImplementedError(_ONLY_COMPILED)


def contact_outputs(cs, cp, cst, cw, u, fk, ws_iface, half_spacing, P_static, row, lay):
    raise NotImplementedError(_ONLY_COMPILED)
