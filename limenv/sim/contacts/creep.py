"""Creep contact (``contact="creep"``): the Hertz contact with guided wheelsets, their
lateral and yaw motion free and driven by Kalker creep forces with saturation, gravitational
stiffness and flange contact (``limenv.vehicle.creep_car``, ``limenv.sim.stages.creep``)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba.extending import overload

from limenv.numba_compat import is_named
from limenv.sim.contacts import hertz
from limenv.sim.contacts.base import ContactModel, free_wheelset_dofs, wheelset_blocks
from limenv.sim.contacts.roles import (
    contact_apply,
    contact_input,
    contact_outputs,
    contact_update,
)
from limenv.sim.stages.contact import apply_contact_forces
from limenv.sim.stages.contact import contact_input as rail_under_wheels
from limenv.sim.stages.creep import (
    apply_creep_forces,
    creep_forces,
    creep_wheel_outputs,
    guided_wheelset_outputs,
)
from limenv.vehicle.creep_car import build_creep_car


class Shared(NamedTuple):
    G: float  # Hertz constant [m/N^(2/3)]
    tol: float  # contact force tolerance relative to the static wheel load
    dofs: np.ndarray  # (n_ws, 4) int64 wheelset z, roll, rail left z, right z in the car DOF
    table: np.ndarray  # (n_tab, 4) contact functions r_L - r_R, delta_L, delta_R, roll
    y0: float  # first lateral displacement of the table [m]
    dy: float  # its spacing [m]
    r0: float  # nominal rolling radius [m]
    b: float  # half the distance of the contact points [m]
    mu: float  # friction coefficient
    clear: float  # flangeway clearance [m]
    kf: float  # flange contact stiffness [N/m]


class Passage(NamedTuple):
    rows: np.ndarray  # the Hertz contacts' (limenv.sim.contacts.hertz.Passage)
    KB: np.ndarray
    QKB: np.ndarray
    S: np.ndarray
    P0: np.ndarray
    kH: np.ndarray
    d0: np.ndarray
    g_rows: np.ndarray  # (B, ncr, nf) lateral (at the contacts) and yaw rows per wheelset
    cols: np.ndarray  # (B, ncr, k) int64 the rows' nonzero columns (padded with zeros)
    vals: np.ndarray  # (B, ncr, k) their values
    g_KB: np.ndarray  # (B, ncr, nf) Khat_inv n
    g_QKB: np.ndarray  # (B, ncr, ni) Q Khat_inv n
    coef: np.ndarray  # (B, ncr/2, 2, 4) Kalker's f11, f22, f23, f33 at the static loads
    damp: np.ndarray  # (B, ncr/2, 2) linear creep damping in the matrices (lateral, yaw)
    J: np.ndarray  # (B, ncr/2, 2, 2) (I - D S)^-1 of the quasi-Newton update per wheelset
    g_S: np.ndarray  # (B, ncr/2, 2, 2) S, the wheelset's compliance of that update


class State(NamedTuple):
    f: np.ndarray  # (B, n_cars, nc) Hertz force beyond the linear tangent [N]
    g: np.ndarray  # (B, n_cars, ncr) creep force beyond the linear damping [N, N m]


class Scratch(NamedTuple):
    r: np.ndarray  # (B, n_cars, nc) rail irregularity under each wheel [m]
    P: np.ndarray  # (B, n_cars, nc) Hertz force of each wheel [N]
    Q: np.ndarray  # (B, n_cars, ncr) lateral rail force on each wheel [N]
    c: np.ndarray  # (B, 2, 4) Kalker's coefficients of a wheelset's wheels at their loads
    y: np.ndarray  # (B, n_cars, n_ws) wheelset lateral displacement to the track [m]
    psi: np.ndarray  # (B, n_cars, n_ws) wheelset yaw to the track [rad]
    J: np.ndarray  # (B, n_cars, n_ws, 4) the update at the step's iterate (curve, flange)
    fresh: np.ndarray  # (B, n_cars, n_ws) int64 1 once J is of this step


def shared(car) -> Shared:
    creep = car.creep
    geo = creep.geometry(car.contact.wheel_radius)
    return Shared(G=float(car.contact.G), tol=float(car.contact.tol),
                  dofs=free_wheelset_dofs(car), table=np.ascontiguousarray(geo.table, dtype=float), y0=geo.y0, dy=geo.dy,
                  r0=float(geo.wheel_radius), b=float(geo.half_spacing),
                  mu=float(creep.friction), clear=float(creep.flangeway_clearance),
                  kf=float(creep.flange_stiffness))


def condense(car, Khat_inv: np.ndarray, Q: np.ndarray, speed: float) -> dict[str, np.ndarray]:
    """The Hertz contacts' constants and the guidance rows of one car (module docstring of
    ``limenv.sim.stages.creep``)."""
    nf = Khat_inv.shape[0]
    rows = np.asarray(car.creep_rows, dtype=float).reshape(-1, nf)
    if not np.isclose(car.creep_speed, speed, rtol=1e-12):
        raise ValueError(f"the car's creep damping is for {car.creep_speed!r} m/s, the "
                         f"passage runs at {speed!r} m/s: build the car for its speed")
    KB = rows @ Khat_inv  # Khat is symmetric (the creep damping in it too)
    S = wheelset_blocks(KB, rows)
    D = np.asarray(car.creep_jacobian, dtype=float).reshape(-1, 2, 2)
    width = max(1, int((rows != 0.0).sum(axis=1).max()))
    cols = np.zeros((rows.shape[0], width), dtype=np.int64)
    vals = np.zeros((rows.shape[0], width))
    for k, row in enumerate(rows):
        nz = np.flatnonzero(row)
        cols[k, :nz.size], vals[k, :nz.size] = nz, row[nz]
    return {**hertz.condense(car, Khat_inv, Q, speed),
            "g_rows": rows, "cols": cols, "vals": vals, "g_KB": KB, "g_QKB": KB @ Q.T,
            "coef": np.asarray(car.creep_coefficients, dtype=float).reshape(-1, 2, 4),
            "damp": np.asarray(car.creep_damping, dtype=float).reshape(-1, 2),
            "J": np.linalg.inv(np.eye(2) - D @ S), "g_S": S}


def state(B: int, n_cars: int, passage) -> State:
    return State(f=np.zeros((B, n_cars, passage.rows.shape[1])),
                 g=np.zeros((B, n_cars, passage.g_rows.shape[1])))


def scratch(B: int, n_cars: int, passage) -> Scratch:
    nc = passage.rows.shape[1]
    n_ws = passage.g_rows.shape[1] // 2
    return Scratch(r=np.zeros((B, n_cars, nc)), P=np.zeros((B, n_cars, nc)),
                   Q=np.zeros((B, n_cars, passage.g_rows.shape[1])), c=np.zeros((B, 2, 4)),
                   y=np.zeros((B, n_cars, n_ws)), psi=np.zeros((B, n_cars, n_ws)),
                   J=np.zeros((B, n_cars, n_ws, 4)),
                   fresh=np.zeros((B, n_cars, n_ws), dtype=np.int64))


hertz.share_roles(Passage, input=False, apply=False, outputs=False)


@overload(contact_input, inline="always")
def _input(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0,
           irr_dx):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, xf, v, car_off, iface_off, ws_iface, half_spacing, irr,
                 irr_x0, irr_dx):
            rail_under_wheels(xf, v, car_off, iface_off, ws_iface, half_spacing, irr, irr_x0,
                              irr_dx, cw.r)
            fresh = cw.fresh
            fresh[:] = 0
        return impl


@overload(contact_apply, inline="always")
def _apply(cs, cp, cst, cw, ws_iface, ubar, fc):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, ws_iface, ubar, fc):
            apply_contact_forces(cst.f, cp.KB, cp.QKB, ubar, fc)
            apply_creep_forces(cst.g, cp.g_KB, cp.g_QKB, ws_iface, ubar, fc)
        return impl


@overload(contact_update, inline="always")
def _update(cs, cp, cst, cw, kin):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, kin):
            vertical_ok = hertz.vertical_update(cs, cp, cst, cw, kin[0])
            return vertical_ok & (creep_forces(cs, cp, cst, cw, kin) <= cs.tol)
        return impl


@overload(contact_outputs, inline="always")
def _outputs(cs, cp, cst, cw, u, fk, ws_iface, half_spacing, P_static, row, lay):
    if is_named(cp, Passage):
        def impl(cs, cp, cst, cw, u, fk, ws_iface, half_spacing, P_static, row, lay):
            hertz.vertical_outputs(cs, cw, u, fk, ws_iface, P_static, row, lay)
            creep_wheel_outputs(cw.Q, cw.P, row, lay)
            guided_wheelset_outputs(cw.y, cw.psi, row, lay)
        return impl


MODEL = ContactModel(
    name="creep",
    summary="the Hertz contact with wheelsets guided by Kalker creep forces (lateral and yaw)",
    car_args=lambda s: (s.vehicle, s.load, s.hertz, s.creep, s.speed, s.dt),
    build_car=build_creep_car,
    Shared=Shared, Passage=Passage, State=State, Scratch=Scratch,
    shared=shared, condense=condense, state=state, scratch=scratch,
    wheel_contacts=lambda passage: passage.P0.shape[1],
    guided_wheelsets=lambda passage: passage.P0.shape[1],
)
