"""The compiled coupled train-bridge step (numba): its arrays and the driver of its stages.

Symbols (per simulation ``b`` of a batch):

- ``q`` (n): bridge modal coordinates (mass-normalised modes), paper Eq. 10-11.
- ``u`` (n_cars, nf): free vehicle DOF, measured from static equilibrium (Eq. 4).
- ``w`` (n_cars, ni): interface coordinates prescribed by the track (wheelsets, Eq. 12)
  and by the reaction plate under each motor: ``w = G(x) q + r(x)`` with ``G`` the
  track-line mode shapes at the coordinate's position and ``r`` the irregularity.

Time integration is Newmark average acceleration (beta = 1/4, gamma = 1/2) of ``u`` and
``q`` together. With ``q' = a1 q + hv`` and ``q'' = a0 q + ha`` at the new time,
``w``, ``w'`` and ``w''`` are affine in ``q_{n+1}`` (the convective terms
``2 v G' q'`` and ``v^2 G'' q`` are kept). Each car's 15 DOF are condensed with
constant matrices factorised once (``Khat_inv``, ``P_K``, ``P_C``, ``T0..T2``), so
a step assembles and solves one modal-sized system::

    [diag(a0 + a1 c_n + w_n^2) + sum_cars G^T (T0 G + T1 G' + T2 G'')] q = rhs

and recovers the cars afterwards. Interface coordinates off the bridge have ``G = 0``
(rigid ground) and cost nothing in the assembly.

The LIM force is nonlinear in the gap. It is treated by fixed-point iteration on the
LIM forces within the step (the coupled matrix does not change, only the right-hand
side), to the tolerance ``lim_tol`` on the force (relative to the design force); the
iteration contracts with the ratio (LIM stiffness) / (a0 * bogie mass) ~ 1e-4.

With the elastic wheel-rail contact (``contact="hertz"``) the wheelsets' vertical and roll
motion and a rail mass under each wheel are car DOF, the Hertz tangent at the static load is
in the constant car matrices, and the rest of each contact force (``ct_f``) is iterated in
the same loop by Newton steps per wheelset (``limenv.sim.stages.contact``), to ``ct_tol``
of the static wheel load; without contacts (``nc = 0``) those stages do not run. On creep
contacts (``contact="creep"``) the wheelsets' lateral and yaw motion are car DOF too, the
linear creep damping is in the car matrices, and the rest of the guidance forces (``cr_f``)
joins the same loop by quasi-Newton steps per wheelset (``limenv.sim.stages.creep``); without
them (``ncr = 0``) those stages do not run either.

The step itself (``advance_passage``) is a short driver over the stages of ``limenv.sim.stages``,
one job each.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from limenv.numba_compat import borrow, borrowed, row_view
from limenv.sim.contacts.registry import CONTACTS  # noqa: F401  (registers the contacts' roles)
from limenv.sim.contacts.roles import (
    contact_apply,
    contact_input,
    contact_outputs,
    contact_update,
)
from limenv.sim.stages import (
    actuator_lag,
    apply_lim_forces,
    assemble_modal,
    car_outputs,
    car_response,
    car_rhs,
    curve_input,
    curve_outputs,
    deck_outputs,
    interface_forces,
    lim_forces,
    modal_load,
    modal_solve_from,
    newmark_history,
    newmark_update,
    plate_clearance,
    track_input,
    track_plane_wheel_outputs,
    window_fits,
    window_outputs,
    window_park,
    window_range,
)

# Status codes written to ``state.status``.
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_COLLISION = 2
STATUS_LIM_NOT_CONVERGED = 3
STATUS_CONTACT_NOT_CONVERGED = 4
STATUS_WINDOW = 5


class SharedModel(NamedTuple):
    """What every passage of a batch shares, built once with the batch: the bridge modes,
    the train layout and the patterns of its matrices, the LIM law, the integrator."""

    # bridge
    diag_a: np.ndarray  # (n,) a0 + a1*c_n + omega_n^2
    cdamp: np.ndarray  # (n,) 2 zeta_n omega_n [1/s]
    omega2: np.ndarray  # (n,) omega_n^2 [1/s^2]
    shape: np.ndarray  # (n_elem, 3, 4, n) cubic coefficients of the track-line shapes
    elem_len: float  # [m]
    bridge_len: float  # [m]
    midspan: np.ndarray  # (n_spans, 2, n) lateral, vertical girder shapes at midspans
    comp_start: np.ndarray  # (3,) int64 first mode with amplitude in each track component
    # layout
    iface_comp: np.ndarray  # (ni,) int64 component code
    iface_off: np.ndarray  # (ni,) x offset from the car centre [m]
    iface_irr: np.ndarray  # (ni,) int64 1 where the rail irregularity applies
    t_count: np.ndarray  # (ni,) int64 coordinates coupled to k through T0, T1
    t_cols: np.ndarray  # (ni, ni) int64 their indices (first t_count[k] entries)
    t2_count: np.ndarray  # (ni,) int64 coordinates coupled to k through T2 (a mass: diagonal)
    t2_cols: np.ndarray  # (ni, ni) int64 their indices
    # the coupled coordinates in groups of 4 that share their mode range (-1 pads a group);
    # per group the union of the coordinates coupled to them through T0|T1 and through T2
    grp: np.ndarray  # (n_grp, 4) int64
    grp_cols: np.ndarray  # (n_grp, ni) int64 (first grp_count entries)
    grp_count: np.ndarray  # (n_grp,) int64
    grp_cols2: np.ndarray  # (n_grp, ni) int64 (first grp_count2 entries)
    grp_count2: np.ndarray  # (n_grp,) int64
    grp_h0: np.ndarray  # (n_grp,) int64 first mode of the coupled coordinates
    # nonzero patterns (count, columns per row) of M|C, K_uw|C_uw, Q|C_wu, K_ww|C_ww|M_ww
    uu_count: np.ndarray
    uu_cols: np.ndarray
    uw_count: np.ndarray
    uw_cols: np.ndarray
    wu_count: np.ndarray
    wu_cols: np.ndarray
    ww_count: np.ndarray
    ww_cols: np.ndarray
    car_off: np.ndarray  # (n_cars,) car centre offset from the train front [m]
    motor_dofs: np.ndarray  # (nm, 3) int64 bogie (z, roll, pitch) DOF per motor
    motor_iface: np.ndarray  # (nm, 2) int64 plate (z, roll) interface per motor
    ws_iface: np.ndarray  # (nws, 3) int64 wheelset (y, roll, z) interface
    obs_rows: np.ndarray  # (n_obs, nf) car-body point accelerations from u''
    half_spacing: float  # contact half spacing B [m]
    # LIM
    lim_params: np.ndarray  # LIM force law parameters (limenv.lim)
    lim_f0: float  # design force [N] (scale of the tolerance)
    lim_z0: float  # design gap [m]
    lim_half_len: float  # [m]
    lim_half_wid: float  # [m]
    min_clearance: float  # [m]
    lim_tol: float  # relative force tolerance of the LIM iteration
    lim_maxit: int
    irr_dx: float  # irregularity grid spacing [m]
    tilt_gravity: int  # 1: the wheels' lateral forces in the rail plane (Scenario.tilt_gravity)
    plate_xi: np.ndarray  # (n_st,) stations along the motor of its clearance [m] (empty: the
    # plate is the deck's plane, the tangent-plane clearance of lim_forces is exact)
    # integrator
    dt: float
    a0: float
    a1: float
    a2: float
    lag_coef: float  # actuator first-order lag per step: 1 - exp(-dt/tau)
    # the window of a viaduct of per-span modal groups (limenv.bridge.viaduct; win_slots = 0:
    # none, the arrays empty): W slots of m modes, span s in slot s % W
    win_slots: int  # W
    win_park: int  # 1: park the spans the train has left (0: integrate every span)
    win_n_spans: int
    win_span_len: float  # [m]
    win_rear: float  # rearmost interface coordinate from the front axle [m]
    win_front: float  # foremost ... [m]
    win_nv: int  # vertical-only modes of a span
    win_cols: np.ndarray  # (W, m) int64 columns of each slot's modes
    win_gvert: np.ndarray  # (n_grp,) int64 1 where a coordinate group couples to vertical ones
    win_R: np.ndarray  # (m, 2, 2) free-vibration step of each mode, (q, q') -> (q, q')
    win_cdamp: np.ndarray  # (m,) 2 zeta omega of one span's modes
    win_w2: np.ndarray  # (m,) omega^2
    win_mid: np.ndarray  # (2, m) one span's midspan shapes (lateral, vertical)
    win_mon: np.ndarray  # (n_mon,) int64 monitored spans, in the order of the deck columns
    # the curve (limenv.sim.curve): 0 on straight track, where its stages do not run
    curved: int
    curve_x0: float  # first car-centre position of the curve tables [m]
    curve_dx: float  # their spacing [m]


class PassageModel(NamedTuple):
    """What differs per passage, each array with a leading ``B``: the motion, the
    irregularity table and the car condensed for the passage's load case and speed. A reset
    rewrites passage ``b``'s entries only (``BatchSimulator.reset``)."""

    # motion and excitation
    speed: np.ndarray  # (B,) [m/s]
    x_front0: np.ndarray  # (B,) front axle position at t = 0 [m]
    irr: np.ndarray  # (B, n_grid, 3, 3) wheelset irregularity table (value, d/dx, d2/dx2)
    irr_x0: np.ndarray  # (B,) first grid point [m]
    plate: np.ndarray  # (B, n_grid, 5) reaction-plate table on the grid of irr
    # (limenv.sim.assembly.plate_table)
    # the car condensed (limenv.sim.assembly.condense_car)
    Khat_inv: np.ndarray  # (B, nf, nf) inverse of K + a0 M + a1 C
    M: np.ndarray  # (B, nf, nf)
    C: np.ndarray  # (B, nf, nf)
    K_uw: np.ndarray  # (B, nf, ni)
    C_uw: np.ndarray  # (B, nf, ni)
    P_K: np.ndarray  # (B, ni, nf) (Khat_inv @ K_uw)^T
    P_C: np.ndarray  # (B, ni, nf) (Khat_inv @ C_uw)^T
    Q: np.ndarray  # (B, ni, nf) K_uw^T + a1 C_uw^T
    QKB: np.ndarray  # (B, nm, 3, ni) (Q Khat_inv)^T restricted to the motor DOF rows
    KB: np.ndarray  # (B, nm, 3, nf) Khat_inv^T restricted to the motor DOF rows
    C_wu: np.ndarray  # (B, ni, nf) C_uw^T
    K_ww: np.ndarray  # (B, ni, ni)
    C_ww: np.ndarray  # (B, ni, ni)
    M_ww: np.ndarray  # (B, ni, ni)
    T0: np.ndarray  # (B, ni, ni) condensed interface impedance on G
    T1: np.ndarray  # (B, ni, ni) ... on G'
    T2: np.ndarray  # (B, ni, ni) ... on G''
    f_static: np.ndarray  # (B, ni) static force of a car on the track [N]
    B_act: np.ndarray  # (B, nf, na) actuator generalized-force map
    P_static: np.ndarray  # (B, nws, 2) static wheel loads incl. LIM [N]
    curve: np.ndarray  # (B, n_curve, nf + ni + nws + n_obs) the curve's table (limenv.sim.curve)


class KernelState(NamedTuple):
    """What a step rewrites: the passages' motion (leading ``B``)."""

    q: np.ndarray  # (B, n)
    qd: np.ndarray
    qdd: np.ndarray
    u: np.ndarray  # (B, n_cars, nf)
    ud: np.ndarray
    udd: np.ndarray
    t: np.ndarray  # (B,)
    f_act: np.ndarray  # (B, n_cars, na) actuator forces [N]
    lim_u: np.ndarray  # (B, n_cars, nm, 3) LIM force on bogie: dF_z (beyond static), M_roll, M_pitch
    lim_w: np.ndarray  # (B, n_cars, nm, 2) LIM force on plate: F_z (total), M_roll
    status: np.ndarray  # (B,) int64
    win_lo: np.ndarray  # (B, 1) int64 first span of the window (viaducts; limenv.bridge.viaduct)
    park_q: np.ndarray  # (B, n_spans, m) parked spans' modal displacement at park_t
    park_qd: np.ndarray  # (B, n_spans, m) ... velocity
    park_t: np.ndarray  # (B, n_spans) [s]
    win_cs: np.ndarray  # (B, 3) int64 comp_start over the spans the train is on
    win_h0: np.ndarray  # (B, n_grp) int64 grp_h0 ... (both rewritten at every step)


class Workspace(NamedTuple):
    """Preallocated scratch arrays of the step (no allocation in the hot loop)."""

    hv: np.ndarray  # (B, n) q'_{n+1} = a1 q_{n+1} + hv
    ha: np.ndarray  # (B, n) q''_{n+1} = a0 q_{n+1} + ha
    rhs0: np.ndarray  # (B, n) bridge right-hand side without the cars
    rslope: np.ndarray  # (B, n_cars, ni) irregularity slope d/dx at each coordinate
    G: np.ndarray  # (B, n_cars, ni, 3, n) shape of each interface coordinate and its x-derivatives
    onb: np.ndarray  # (B, n_cars, ni) int64: 1 where the coordinate is on the bridge
    wc: np.ndarray  # (B, n_cars, ni, 3) parts of w, w', w'' independent of q_{n+1}
    base_u: np.ndarray  # (B, n_cars, nf) car right-hand side without LIM forces
    hu_v: np.ndarray  # (B, nf) u'_{n+1} = a1 u_{n+1} + hu_v (one car at a time)
    hu_a: np.ndarray  # (B, nf) u''_{n+1} = a0 u_{n+1} + hu_a
    fc: np.ndarray  # (B, n_cars, ni) interface force for q_{n+1} = 0
    ubar: np.ndarray  # (B, n_cars, nf) car DOF for q_{n+1} = 0
    ubar0: np.ndarray  # (B, n_cars, nf) ... without LIM forces
    fc0: np.ndarray  # (B, n_cars, ni) interface force for q_{n+1} = 0 without LIM forces
    A: np.ndarray  # (B, n, n) coupled modal matrix, then its LU factors
    qs: np.ndarray  # (B, n) quasi-static modal response to the static car loads
    H4: np.ndarray  # (B, 4, n) T0 G + T1 G' + T2 G'' of a group of 4 coordinates
    q1: np.ndarray  # (B, n)
    u1: np.ndarray  # (B, n_cars, nf)
    w1: np.ndarray  # (B, n_cars, ni)
    gq: np.ndarray  # (B, n_cars, ni, 3) G q, G' q, G'' q
    fk: np.ndarray  # (B, n_cars, ni) interface forces of the accepted step
    kappa: np.ndarray  # (B, n_cars, nws) track curvature at each wheelset [1/m]


def make_workspace(B: int, n: int, n_cars: int, nf: int, ni: int, nws: int = 0) -> Workspace:
    z = np.zeros
    return Workspace(
        hv=z((B, n)), ha=z((B, n)), rhs0=z((B, n)),
        rslope=z((B, n_cars, ni)),
        G=z((B, n_cars, ni, 3, n)), onb=z((B, n_cars, ni), dtype=np.int64),
        wc=z((B, n_cars, ni, 3)), base_u=z((B, n_cars, nf)), hu_v=z((B, nf)), hu_a=z((B, nf)),
        fc=z((B, n_cars, ni)), ubar=z((B, n_cars, nf)), ubar0=z((B, n_cars, nf)),
        fc0=z((B, n_cars, ni)), A=z((B, n, n)),
        qs=z((B, n)), H4=z((B, 4, n)), q1=z((B, n)), u1=z((B, n_cars, nf)), w1=z((B, n_cars, ni)),
        gq=z((B, n_cars, ni, 3)), fk=z((B, n_cars, ni)), kappa=z((B, n_cars, nws)),
    )


class Layout(NamedTuple):
    """Column offsets of the per-step output signals (see ``limenv.sim.outputs``)."""

    t: int
    x_front: int
    gap: int  # n_cars*nm
    gap_min: int  # n_cars*nm
    lim_force: int  # n_cars*nm
    deck_disp: int  # n_spans*2 (lateral, vertical)
    deck_acc: int  # n_spans*2
    deck_static: int  # n_spans*2 quasi-static displacement under the static car loads
    obs_acc: int  # n_cars*n_obs
    wheel_load: int  # n_cars*nws*2 (left, right)
    lateral_force: int  # n_cars*nws
    qp_flange: int  # n_cars*nws
    qp_prop: int  # n_cars*nws
    dpp: int  # n_cars*nws*2
    stroke: int  # n_cars*na
    act_force: int  # n_cars*na
    lim_iters: int  # 1
    contact_loss: int  # n_cars*nws*2 on elastic contacts (1: the wheel is off its rail), else 0
    wheel_lateral_force: int  # n_cars*nws*2 lateral force of each wheel on its rail
    qp_wheel: int  # n_cars*nws per-wheel Q/P, the larger of the wheelset's two wheels
    wheelset_z: int  # n_cars*n_contact_ws free wheelsets' vertical displacement
    wheelset_roll: int  # n_cars*n_contact_ws ... roll
    rail_z: int  # n_cars*n_contact_ws*2 rail masses' vertical displacement
    wheelset_y: int  # n_cars*n_guided_ws guided wheelsets' lateral displacement to the track
    wheelset_yaw: int  # n_cars*n_guided_ws ... yaw
    width: int


class SolverArgs(NamedTuple):
    """The solver's arrays of a batch, the leading arguments of the compiled entry points
    (``step_batch(*solver, ...)``): what the passages share, what is their own, their state,
    the scratch and the output columns, then the wheel-rail contact's four tuples
    (``limenv.sim.contacts.roles``: its model's ``Shared``, ``Passage``, ``State`` and
    ``Scratch``). The contact's tuples are arguments of their own, not fields of the others:
    numba's parallel loops take only flat tuples."""

    shared: SharedModel
    passages: PassageModel
    state: KernelState
    ws: Workspace
    layout: Layout
    contact_shared: tuple
    contact_passages: tuple
    contact_state: tuple
    contact_scratch: tuple


# ----------------------------------------------------------------------------------
# the step
#
# The stages are inlined into the driver. numba counts a reference to an array at every
# inlined call that takes it (a tuple: to each array it holds), which in the step's loops
# costs more than the arithmetic of a small train; the driver hands the stages borrowed
# views (``limenv.numba_compat.borrow``), which numba does not count.


@njit(cache=True, nogil=True)
def advance_passage(m, p, st, ws, contact, b, currents, act_cmd, n_sub, out, lay):
    """Advance passage ``b`` by up to ``n_sub`` physics steps, writing the outputs of step k
    into ``out[k]``; returns the steps taken (fewer when the status turns non-OK).

    ``m`` is the batch's ``SharedModel``, ``p`` its ``PassageModel``, ``st`` its
    ``KernelState``, ``ws`` its ``Workspace``, ``contact`` the contact's four tuples
    (``SolverArgs.contact_shared`` ... ``contact_scratch``). One step is the
    pipeline of ``limenv.sim.stages``: the Newmark history, the actuator lag, the track
    kinematics, the cars' right-hand sides, the modal assembly, the fixed point on the
    nonlinear interface forces (the LIM forces and the wheel-rail contact's, through its
    roles, ``limenv.sim.contacts.roles``), the Newmark update and the outputs. The stages
    take borrowed views (``limenv.numba_compat``) of the arguments, so the step counts no
    references: ``m`` and the contact's shared tuple borrowed, and the passage's rows of
    ``p``, ``st``, ``ws`` and of the contact's other tuples.
    """
    m = borrowed(m)
    P = row_view(p, b)  # the passage's car (condensed for it) and track
    S = row_view(st, b)  # its state
    W = row_view(ws, b)  # its scratch
    t_all = borrow(st.t)
    status_all = borrow(st.status)
    currents = borrow(currents)
    act_cmd = borrow(act_cmd)
    out = borrow(out)
    v = P.speed
    a0 = m.a0
    a1 = m.a1
    a2 = m.a2
    nm = m.motor_dofs.shape[0]
    tol = m.lim_tol * m.lim_f0
    cs = borrowed(contact[0])
    cp = row_view(contact[1], b)
    cst = row_view(contact[2], b)
    cw = row_view(contact[3], b)
    patterns = (m.uu_count, m.uu_cols, m.uw_count, m.uw_cols, m.wu_count, m.wu_cols,
                m.ww_count, m.ww_cols)
    kin = (W.u1, S.u, S.ud, W.w1, W.gq, W.wc, W.onb, W.rslope, v, a1, m.ws_iface, W.kappa)
    nf = S.u.shape[1]
    ni = W.fc0.shape[1]
    nws = W.kappa.shape[1]
    n_obs = m.obs_rows.shape[0]

    # a viaduct's window (limenv.bridge.viaduct): first modes and deck positions follow it
    windowed = m.win_slots > 0
    win_lo = S.win_lo
    cstart = S.win_cs if windowed else m.comp_start
    gh0 = S.win_h0 if windowed else m.grp_h0
    for step in range(n_sub):
        row = out[step]
        t1 = t_all[b] + m.dt
        xf = P.x_front0 + v * t1
        x_win = 0.0
        if windowed:
            if not window_fits(xf, m.win_front, m.win_span_len, m.win_n_spans, win_lo,
                               m.win_slots):
                return step  # beyond the window: the entry points set STATUS_WINDOW
            x_win = window_range(xf, m.win_front, m.win_span_len, m.win_n_spans, m.win_slots,
                                 m.win_nv, win_lo, m.win_gvert, m.diag_a.shape[0], cstart, gh0)

        newmark_history(S.q, S.qd, S.qdd, m.cdamp, a0, a1, a2, W.hv, W.ha, W.rhs0)
        actuator_lag(act_cmd, m.lag_coef, S.f_act)
        n_on = track_input(xf - x_win, v, m.car_off, m.iface_off, m.iface_comp, m.iface_irr,
                           cstart, m.shape, m.elem_len, m.bridge_len - x_win, P.irr,
                           P.irr_x0 - x_win, m.irr_dx, P.plate, W.hv, W.ha, W.G, W.onb,
                           W.rslope, W.wc)
        car_rhs(S.u, S.ud, S.udd, S.f_act, W.wc, a0, a1, a2, P, patterns, W.hu_v, W.hu_a,
                W.base_u, W.ubar0, W.fc0)
        if m.curved:
            curve_input(xf, m.car_off, P.curve, m.curve_x0, m.curve_dx, W.ubar0, W.fc0,
                        W.kappa)
        contact_input(cs, cp, cst, cw, xf, v, m.car_off, m.iface_off, m.ws_iface,
                      m.half_spacing, P.irr, P.irr_x0, m.irr_dx)
        coupled = n_on > 0
        if coupled:
            assemble_modal(m.diag_a, P.T0, P.T1, P.T2, W.G, W.onb, cstart, m.iface_comp,
                           m.grp, m.grp_cols, m.grp_count, m.grp_cols2, m.grp_count2,
                           gh0, W.H4, W.A)

        # fixed point on the LIM and contact forces: the matrix is fixed, the right-hand
        # side changes
        iters = 0
        converged = False
        contact_ok = True
        while True:
            iters += 1
            apply_lim_forces(W.ubar0, W.fc0, S.lim_u, S.lim_w, m.lim_f0, P.KB, P.QKB,
                             m.motor_iface, W.ubar, W.fc)
            contact_apply(cs, cp, cst, cw, m.ws_iface, W.ubar, W.fc)
            modal_load(W.rhs0, W.fc, W.G, W.onb, cstart, m.iface_comp, W.q1)
            modal_solve_from(W.A, m.diag_a, coupled, cstart, W.q1)
            car_response(W.q1, v, a1, W.ubar, W.wc, W.G, W.onb, cstart, m.iface_comp,
                         P.P_K, P.P_C, W.u1, W.gq, W.w1)
            change, collide = lim_forces(W.u1, W.w1, W.gq, W.rslope, currents, m.motor_dofs,
                                         m.motor_iface, m.lim_params, m.lim_f0, m.lim_z0,
                                         m.lim_half_len, m.lim_half_wid, m.min_clearance,
                                         S.lim_u, S.lim_w, row, lay.gap, lay.gap_min,
                                         lay.lim_force)
            contact_ok = contact_update(cs, cp, cst, cw, kin)
            # the LIM forces stored now belong to (u1, w1); the accepted step used the
            # previous iterate, within the tolerance
            if (nm == 0 or change <= tol) and contact_ok:
                converged = True
                break
            if iters >= m.lim_maxit:
                break

        if nm > 0 and m.plate_xi.shape[0] > 0:
            collide = plate_clearance(xf, m.car_off, m.iface_off, W.u1, W.w1, W.gq, W.rslope,
                                      m.motor_dofs, m.motor_iface, P.plate, P.irr_x0, m.irr_dx,
                                      m.plate_xi, m.lim_z0, m.lim_half_wid, m.min_clearance,
                                      row, lay.gap_min)
        finite = newmark_update(W.q1, W.u1, a0, a1, a2, S.q, S.qd, S.qdd, S.u, S.ud, S.udd)
        t_all[b] = t1

        row[lay.t] = t1
        row[lay.x_front] = xf
        deck_outputs(S.q, S.qdd, P.f_static, W.G, W.onb, cstart, m.iface_comp,
                     m.midspan, m.omega2, W.qs, row, lay.deck_disp, lay.deck_acc,
                     lay.deck_static)
        if windowed:
            window_outputs(t1, m.dt, win_lo, m.win_cols, m.win_mon, m.win_R, m.win_cdamp,
                           m.win_w2, m.win_mid, S.q, S.qdd, W.qs, S.park_q, S.park_qd,
                           S.park_t, row, lay.deck_disp, lay.deck_acc, lay.deck_static)
        car_outputs(S.u, S.udd, S.f_act, m.obs_rows, P.B_act, row, lay.obs_acc, lay.stroke,
                    lay.act_force)
        if m.curved:
            curve_outputs(xf, m.car_off, P.curve, m.curve_x0, m.curve_dx, nf, ni, nws, row,
                          lay.obs_acc, n_obs, lay.stroke, P.B_act.shape[1])
        interface_forces(W.q1, W.fc, W.G, W.onb, cstart, m.iface_comp, P.T0, P.T1, P.T2,
                         m.t_count, m.t_cols, m.t2_count, m.t2_cols, W.gq, W.fk)
        contact_outputs(cs, cp, cst, cw, S.u, W.fk, m.ws_iface, m.half_spacing, P.P_static, row,
                        lay)
        if m.tilt_gravity:
            track_plane_wheel_outputs(xf, m.car_off, m.iface_off, m.ws_iface, m.iface_irr,
                                      W.w1, P.irr, P.irr_x0, m.irr_dx, row, lay)
        row[lay.lim_iters] = iters
        if windowed and m.win_park:  # after the outputs, which read the slots as G has them
            window_park(xf, m.win_rear, m.win_span_len, m.win_n_spans, m.win_cols, t1, win_lo,
                        S.q, S.qd, S.qdd, S.park_q, S.park_qd, S.park_t)

        status = STATUS_OK if finite else STATUS_NONFINITE
        if collide:
            status = STATUS_COLLISION
        if not converged and status == STATUS_OK:
            status = STATUS_LIM_NOT_CONVERGED if contact_ok else STATUS_CONTACT_NOT_CONVERGED
        status_all[b] = status
        if status != STATUS_OK:
            return step + 1
    return n_sub


@njit(cache=True, nogil=True)
def _window_status(status, done, n_steps, b):
    """A passage that stopped early with its status still OK stopped at the end of its
    viaduct's window (``advance_passage``): give it that status."""
    if done[b] < n_steps[b] and status[b] == STATUS_OK:
        status[b] = STATUS_WINDOW


@njit(cache=True, nogil=True)
def step_batch(m, p, st, ws, lay, cs, cp, cst, cw, currents, act_cmd, n_steps, out, done):
    """Advance every passage ``b`` of the batch by ``n_steps[b]`` physics steps, serially
    (without holding the GIL, so that other Python threads, e.g. a recorder's sender, run
    meanwhile); a passage with ``n_steps[b] = 0`` stays where it is.

    m, p, st, ws, lay, cs, cp, cst, cw: the batch's ``SolverArgs`` (shared model, passage
    model, state, workspace, output columns, the contact's tuples); currents: (B,
    n_cars*nm) current factors I/I0; act_cmd: (B, n_cars*na) actuator force commands [N];
    n_steps: (B,) int64, at most out.shape[1]; out: (B, R, width) per-step outputs (the rows
    past a passage's steps untouched); done: (B,) steps actually taken (fewer when a passage
    stopped with a non-OK status).
    """
    for b in range(st.q.shape[0]):
        done[b] = advance_passage(m, p, st, ws, (cs, cp, cst, cw), b, currents[b], act_cmd[b],
                                  n_steps[b], out[b], lay)
        _window_status(st.status, done, n_steps, b)


# numba's parallel loops take tuples only as the function's own arguments, so the entry
# points take the fields of ``SolverArgs`` one by one.
@njit(cache=True, parallel=True, nogil=True)
def step_batch_parallel(m, p, st, ws, lay, cs, cp, cst, cw, currents, act_cmd, n_steps, out,
                        done):
    """``step_batch`` with the passages spread over the CPU cores."""
    for k in prange(st.q.shape[0]):
        # prange's index is unsigned: as int64 the loop calls the very specialisation of
        # advance_passage (and _window_status) that step_batch compiled, not one more
        b = np.int64(k)
        done[b] = advance_passage(m, p, st, ws, (cs, cp, cst, cw), b, currents[b], act_cmd[b],
                                  n_steps[b], out[b], lay)
        _window_status(st.status, done, n_steps, b)
