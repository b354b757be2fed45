"""The compiled coupled train-bridge step (numba).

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
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit, prange

from limenv.lim import lim_force

# Status codes written to ``state.status``.
STATUS_OK = 0
STATUS_NONFINITE = 1
STATUS_COLLISION = 2
STATUS_LIM_NOT_CONVERGED = 3


class KernelModel(NamedTuple):
    """Time-invariant arrays of a batch of ``B`` simulations on one bridge.

    Arrays with a leading ``B`` differ per simulation (speed, load case,
    irregularity sample); the bridge and the train layout are shared.
    """

    # bridge (shared)
    diag_a: np.ndarray  # (n,) a0 + a1*c_n + omega_n^2
    cdamp: np.ndarray  # (n,) 2 zeta_n omega_n [1/s]
    omega2: np.ndarray  # (n,) omega_n^2 [1/s^2]
    shape: np.ndarray  # (n_elem, 3, 4, n) cubic coefficients of the track-line shapes
    elem_len: float  # [m]
    bridge_len: float  # [m]
    midspan: np.ndarray  # (n_spans, 2, n) lateral, vertical girder shapes at midspans
    comp_start: np.ndarray  # (3,) int64 first mode with amplitude in each track component
    # vehicle (per simulation)
    Khat_inv: np.ndarray  # (B, nf, nf) inverse of K + a0 M + a1 C
    M: np.ndarray  # (B, nf, nf)
    C: np.ndarray  # (B, nf, nf)
    K_uw: np.ndarray  # (B, nf, ni)
    C_uw: np.ndarray  # (B, nf, ni)
    P_K: np.ndarray  # (B, nf, ni) Khat_inv @ K_uw
    P_C: np.ndarray  # (B, nf, ni) Khat_inv @ C_uw
    Q: np.ndarray  # (B, ni, nf) K_uw^T + a1 C_uw^T
    QKB: np.ndarray  # (B, ni, nm, 3) Q Khat_inv restricted to the motor DOF columns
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
    # layout (shared)
    iface_comp: np.ndarray  # (ni,) int64 component code
    iface_off: np.ndarray  # (ni,) x offset from the car centre [m]
    iface_irr: np.ndarray  # (ni,) int64 1 where the rail irregularity applies
    t_count: np.ndarray  # (ni,) int64 coordinates coupled to k through T0, T1, T2
    t_cols: np.ndarray  # (ni, ni) int64 their indices (first t_count[k] entries)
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
    lim_params: np.ndarray  # LIM force law parameters (limenv.lim)
    lim_f0: float  # design force [N] (scale of the tolerance)
    lim_z0: float  # design gap [m]
    lim_half_len: float  # [m]
    lim_half_wid: float  # [m]
    min_clearance: float  # [m]
    lim_tol: float  # relative force tolerance of the LIM iteration
    lim_maxit: int
    # motion and excitation (per simulation)
    speed: np.ndarray  # (B,) [m/s]
    x_front0: np.ndarray  # (B,) front axle position at t = 0 [m]
    irr: np.ndarray  # (B, n_grid, 3, 3) wheelset irregularity table (value, d/dx, d2/dx2)
    irr_x0: np.ndarray  # (B,) first grid point [m]
    irr_dx: float  # grid spacing [m]
    # integrator
    dt: float
    a0: float
    a1: float
    a2: float
    lag_coef: float  # actuator first-order lag per step: 1 - exp(-dt/tau)


class KernelState(NamedTuple):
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


class Workspace(NamedTuple):
    """Preallocated scratch arrays of the step (no allocation in the hot loop)."""

    hv: np.ndarray  # (B, n) q'_{n+1} = a1 q_{n+1} + hv
    ha: np.ndarray  # (B, n) q''_{n+1} = a0 q_{n+1} + ha
    rhs0: np.ndarray  # (B, n) bridge right-hand side without the cars
    shp: np.ndarray  # (B, 3, n) shape of one component at one point: derivative, mode
    rr: np.ndarray  # (B, 3) irregularity at one point: value, d/dt, d2/dt2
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
    Hk: np.ndarray  # (B, n)
    q1: np.ndarray  # (B, n)
    u1: np.ndarray  # (B, n_cars, nf)
    w1: np.ndarray  # (B, n_cars, ni)
    gq: np.ndarray  # (B, n_cars, ni, 3) G q, G' q, G'' q
    fk: np.ndarray  # (B, ni)


def make_workspace(B: int, n: int, n_cars: int, nf: int, ni: int) -> Workspace:
    z = np.zeros
    return Workspace(
        hv=z((B, n)), ha=z((B, n)), rhs0=z((B, n)), shp=z((B, 3, n)), rr=z((B, 3)),
        rslope=z((B, n_cars, ni)),
        G=z((B, n_cars, ni, 3, n)), onb=z((B, n_cars, ni), dtype=np.int64),
        wc=z((B, n_cars, ni, 3)), base_u=z((B, n_cars, nf)), hu_v=z((B, nf)), hu_a=z((B, nf)),
        fc=z((B, n_cars, ni)), ubar=z((B, n_cars, nf)), ubar0=z((B, n_cars, nf)),
        fc0=z((B, n_cars, ni)), A=z((B, n, n)),
        Hk=z((B, n)), q1=z((B, n)), u1=z((B, n_cars, nf)), w1=z((B, n_cars, ni)),
        gq=z((B, n_cars, ni, 3)), fk=z((B, ni)),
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
    width: int


# ----------------------------------------------------------------------------------
# pieces


@njit(cache=True, inline="always")
def _shape_at(shape, elem_len, n_elem, x, comp, start, out):
    """Track-line mode shape of component ``comp`` and its x-derivatives at ``x`` ->
    out[deriv, mode] for modes ``start..n-1`` (the others have no amplitude there)."""
    k = int(x / elem_len)
    if k >= n_elem:
        k = n_elem - 1
    if k < 0:
        k = 0
    s = x - k * elem_len
    s2 = s * s
    n = shape.shape[3]
    for j in range(start, n):
        c0 = shape[k, comp, 0, j]
        c1 = shape[k, comp, 1, j]
        c2 = shape[k, comp, 2, j]
        c3 = shape[k, comp, 3, j]
        out[0, j] = c0 + c1 * s + c2 * s2 + c3 * s2 * s
        out[1, j] = c1 + 2.0 * c2 * s + 3.0 * c3 * s2
        out[2, j] = 2.0 * c2 + 6.0 * c3 * s


@njit(cache=True, inline="always")
def _irr_at(irr, b, x0, dx, x, comp, v, out):
    """Irregularity of one component at ``x``: value and time derivatives at speed v.

    Cubic Hermite of (value, slope) for the value, of (slope, curvature) for the
    slope, linear for the curvature.
    """
    n = irr.shape[1]
    p = (x - x0) / dx
    i = int(np.floor(p))
    if i < 0:
        i = 0
        p = 0.0
    if i > n - 2:
        i = n - 2
        p = float(n - 1)
    s = p - i
    h00 = 2 * s**3 - 3 * s**2 + 1
    h10 = s**3 - 2 * s**2 + s
    h01 = -2 * s**3 + 3 * s**2
    h11 = s**3 - s**2
    f0 = irr[b, i, comp, 0]
    f1 = irr[b, i + 1, comp, 0]
    d0 = irr[b, i, comp, 1]
    d1 = irr[b, i + 1, comp, 1]
    e0 = irr[b, i, comp, 2]
    e1 = irr[b, i + 1, comp, 2]
    val = h00 * f0 + h10 * dx * d0 + h01 * f1 + h11 * dx * d1
    slope = h00 * d0 + h10 * dx * e0 + h01 * d1 + h11 * dx * e1
    curv = (1.0 - s) * e0 + s * e1
    out[0] = val
    out[1] = v * slope  # dr/dt = v dr/dx
    out[2] = v * v * curv  # d2r/dt2 = v^2 d2r/dx2


# Dot products sum X[..., j] y[j] for j in [start, stop) over a row of a 2-D, 3-D or 5-D
# array given by its leading indices (indexing in place creates no reference-counted views
# in the inner loops), with four independent partial sums: a fixed summation order,
# reproducible bit for bit, that does not wait on one add chain.
@njit(cache=True, inline="always")
def _dot2(X, i, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = start
    while j + 3 < stop:
        s0 += X[i, j] * y[j]
        s1 += X[i, j + 1] * y[j + 1]
        s2 += X[i, j + 2] * y[j + 2]
        s3 += X[i, j + 3] * y[j + 3]
        j += 4
    while j < stop:
        s0 += X[i, j] * y[j]
        j += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _dot3(X, i0, i1, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = start
    while j + 3 < stop:
        s0 += X[i0, i1, j] * y[j]
        s1 += X[i0, i1, j + 1] * y[j + 1]
        s2 += X[i0, i1, j + 2] * y[j + 2]
        s3 += X[i0, i1, j + 3] * y[j + 3]
        j += 4
    while j < stop:
        s0 += X[i0, i1, j] * y[j]
        j += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _dot5(X, i0, i1, i2, i3, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = start
    while j + 3 < stop:
        s0 += X[i0, i1, i2, i3, j] * y[j]
        s1 += X[i0, i1, i2, i3, j + 1] * y[j + 1]
        s2 += X[i0, i1, i2, i3, j + 2] * y[j + 2]
        s3 += X[i0, i1, i2, i3, j + 3] * y[j + 3]
        j += 4
    while j < stop:
        s0 += X[i0, i1, i2, i3, j] * y[j]
        j += 1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True)
def _lu_inplace(A, n):
    """LU factorisation without pivoting (the matrix is strongly diagonally dominant:
    a0 = 4/dt^2 on the diagonal against moving-mass terms of order m_w phi^2)."""
    for k in range(n):
        piv = A[k, k]
        for i in range(k + 1, n):
            A[i, k] /= piv
        for i in range(k + 1, n):
            lik = A[i, k]
            if lik != 0.0:
                for j in range(k + 1, n):
                    A[i, j] -= lik * A[k, j]


@njit(cache=True)
def _lu_solve(A, n, b):
    for i in range(n):
        b[i] -= _dot2(A, i, b, 0, i)
    for i in range(n - 1, -1, -1):
        b[i] = (b[i] - _dot2(A, i, b, i + 1, n)) / A[i, i]


@njit(cache=True, inline="always")
def _lim_update(m, b, st, ws, c, u1, w1, currents, row, lay):
    """LIM forces of the motors of car ``c`` for car DOF ``u1[c]`` and plate coordinates
    ``w1[c]``; stores them in the state and the gap outputs in ``row``. Returns
    (largest change of a force component [N], collision flag)."""
    nm = m.motor_dofs.shape[0]
    change = 0.0
    collide = False
    for k in range(nm):
        dz = u1[c, m.motor_dofs[k, 0]] - w1[c, m.motor_iface[k, 0]]  # paper Eq. 2
        # nose-down pitch closes the gap ahead; the plate tilts with the deck (and track)
        pz = m.motor_iface[k, 0]
        plate_slope = ws.gq[b, c, pz, 1] + ws.rslope[b, c, pz]
        slope_x = -u1[c, m.motor_dofs[k, 2]] - plate_slope
        slope_y = u1[c, m.motor_dofs[k, 1]] - w1[c, m.motor_iface[k, 1]]
        cf = currents[c * nm + k]
        res = lim_force(dz, slope_x, slope_y, cf * cf, m.lim_params)
        F = res[0]
        My = res[1]
        Mx = res[2]
        gmin = (m.lim_z0 + dz - abs(slope_x) * m.lim_half_len
                - abs(slope_y) * m.lim_half_wid)
        if gmin <= m.min_clearance:
            collide = True
        # on the bogie: attraction F downwards (beyond the static F0), roll -Mx, pitch +My
        nu0 = -(F - m.lim_f0)
        nu1 = -Mx
        nu2 = My
        d = abs(nu0 - st.lim_u[b, c, k, 0])
        d = max(d, abs(nu1 - st.lim_u[b, c, k, 1]) / m.lim_half_wid)
        d = max(d, abs(nu2 - st.lim_u[b, c, k, 2]) / m.lim_half_len)
        change = max(change, d)
        st.lim_u[b, c, k, 0] = nu0
        st.lim_u[b, c, k, 1] = nu1
        st.lim_u[b, c, k, 2] = nu2
        st.lim_w[b, c, k, 0] = F
        st.lim_w[b, c, k, 1] = Mx
        j = c * nm + k
        row[lay.gap + j] = m.lim_z0 + dz
        row[lay.gap_min + j] = gmin
        row[lay.lim_force + j] = F
    return change, collide


@njit(cache=True, inline="always")
def _car_constant_parts(m, b, st, ws, c):
    """ubar: the car's new DOF for q_{n+1} = 0, and fc: its interface forces for
    q_{n+1} = 0, for the current LIM forces. The LIM-free parts ``ubar0``, ``fc0`` are
    formed once per step; the LIM forces enter through the motor columns of Khat_inv and
    of Q Khat_inv."""
    nf = m.M.shape[1]
    ni = m.iface_comp.shape[0]
    nm = m.motor_dofs.shape[0]
    for i in range(nf):
        acc = ws.ubar0[b, c, i]
        for k in range(nm):
            for j in range(3):
                acc += m.Khat_inv[b, i, m.motor_dofs[k, j]] * st.lim_u[b, c, k, j]
        ws.ubar[b, c, i] = acc
    for i in range(ni):
        acc = ws.fc0[b, c, i]
        for k in range(nm):
            for j in range(3):
                acc -= m.QKB[b, i, k, j] * st.lim_u[b, c, k, j]
        ws.fc[b, c, i] = acc
    for k in range(nm):
        ws.fc[b, c, m.motor_iface[k, 0]] += st.lim_w[b, c, k, 0] - m.lim_f0
        ws.fc[b, c, m.motor_iface[k, 1]] += st.lim_w[b, c, k, 1]


@njit(cache=True, inline="always")
def _recover_car(m, b, ws, c, q1, u1, w1, full):
    """Interface displacements and car DOF for the modal solution ``q1``.

    With ``full`` False only what the LIM forces need (the motor DOF of ``u``, and
    ``G q``, ``G' q`` for ``w`` and the plate slope); with ``full`` also ``G'' q`` and
    every DOF."""
    nf = m.M.shape[1]
    ni = m.iface_comp.shape[0]
    nm = m.motor_dofs.shape[0]
    n = q1.shape[0]
    v = m.speed[b]
    for k in range(ni):
        if ws.onb[b, c, k]:
            j0 = m.comp_start[m.iface_comp[k]]
            ws.gq[b, c, k, 0] = _dot5(ws.G, b, c, k, 0, q1, j0, n)
            ws.gq[b, c, k, 1] = _dot5(ws.G, b, c, k, 1, q1, j0, n)
            if full:
                ws.gq[b, c, k, 2] = _dot5(ws.G, b, c, k, 2, q1, j0, n)
        else:
            ws.gq[b, c, k, 0] = 0.0
            ws.gq[b, c, k, 1] = 0.0
            ws.gq[b, c, k, 2] = 0.0
        w1[c, k] = ws.gq[b, c, k, 0] + ws.wc[b, c, k, 0]
    if full:
        for i in range(nf):
            u1[c, i] = _car_dof(m, b, ws, c, i, v)
    else:
        for k in range(nm):
            for j in range(3):
                i = m.motor_dofs[k, j]
                u1[c, i] = _car_dof(m, b, ws, c, i, v)


@njit(cache=True, inline="always")
def _car_dof(m, b, ws, c, i, v):
    """Car DOF ``i`` = ubar_i - P_K w_q - P_C w_q' over the coordinates on the bridge."""
    ni = m.iface_comp.shape[0]
    acc = ws.ubar[b, c, i]
    for k in range(ni):
        if ws.onb[b, c, k]:
            wq0 = ws.gq[b, c, k, 0]
            wq1 = m.a1 * wq0 + v * ws.gq[b, c, k, 1]
            acc -= m.P_K[b, i, k] * wq0 + m.P_C[b, i, k] * wq1
    return acc


@njit(cache=True)
def _substep(m, st, ws, b, currents, act_cmd, row, lay):
    """Advance simulation ``b`` by one physics step; write its outputs into ``row``."""
    n = m.diag_a.shape[0]
    n_cars = st.u.shape[1]
    nf = st.u.shape[2]
    ni = m.iface_comp.shape[0]
    na = m.B_act.shape[2]
    nm = m.motor_dofs.shape[0]
    nws = m.ws_iface.shape[0]
    n_elem = m.shape.shape[0]
    v = m.speed[b]
    a0 = m.a0
    a1 = m.a1
    a2 = m.a2
    t1 = st.t[b] + m.dt
    xf = m.x_front0[b] + v * t1
    q = st.q[b]
    qd = st.qd[b]
    qdd = st.qdd[b]
    hv = ws.hv[b]
    ha = ws.ha[b]
    rhs0 = ws.rhs0[b]
    for j in range(n):
        hv[j] = -a1 * q[j] - qd[j]
        ha[j] = -a0 * q[j] - a2 * qd[j] - qdd[j]
        rhs0[j] = -ha[j] - m.cdamp[j] * hv[j]
    shp = ws.shp[b]
    rr = ws.rr[b]
    n_on_total = 0
    for c in range(n_cars):
        for a in range(na):
            st.f_act[b, c, a] += (act_cmd[c * na + a] - st.f_act[b, c, a]) * m.lag_coef
        xc = xf + m.car_off[c]
        for k in range(ni):
            xk = xc + m.iface_off[k]
            comp = m.iface_comp[k]
            j0 = m.comp_start[comp]
            if 0.0 <= xk <= m.bridge_len:
                ws.onb[b, c, k] = 1
                n_on_total += 1
                _shape_at(m.shape, m.elem_len, n_elem, xk, comp, j0, shp)
                for d in range(3):
                    for j in range(j0, n):
                        ws.G[b, c, k, d, j] = shp[d, j]
            else:
                ws.onb[b, c, k] = 0
            if m.iface_irr[k]:
                _irr_at(m.irr, b, m.irr_x0[b], m.irr_dx, xk, comp, v, rr)
            else:
                rr[0] = 0.0
                rr[1] = 0.0
                rr[2] = 0.0
            ws.rslope[b, c, k] = rr[1] / v
            # parts of w, w', w'' that do not depend on q_{n+1}
            w0 = rr[0]
            w1 = rr[1]
            w2 = rr[2]
            if ws.onb[b, c, k]:
                w1 += _dot5(ws.G, b, c, k, 0, hv, j0, n)
                w2 += (_dot5(ws.G, b, c, k, 0, ha, j0, n)
                       + 2.0 * v * _dot5(ws.G, b, c, k, 1, hv, j0, n))
            ws.wc[b, c, k, 0] = w0
            ws.wc[b, c, k, 1] = w1
            ws.wc[b, c, k, 2] = w2
        # the car's right-hand side without LIM forces: Newmark history + track input
        hu_v = ws.hu_v[b]
        hu_a = ws.hu_a[b]
        for j in range(nf):
            hu_v[j] = -a1 * st.u[b, c, j] - st.ud[b, c, j]
            hu_a[j] = -a0 * st.u[b, c, j] - a2 * st.ud[b, c, j] - st.udd[b, c, j]
        for i in range(nf):
            acc = 0.0
            for p in range(m.uu_count[i]):
                j = m.uu_cols[i, p]
                acc -= m.M[b, i, j] * hu_a[j] + m.C[b, i, j] * hu_v[j]
            for p in range(m.uw_count[i]):
                k = m.uw_cols[i, p]
                acc -= m.K_uw[b, i, k] * ws.wc[b, c, k, 0] + m.C_uw[b, i, k] * ws.wc[b, c, k, 1]
            for a in range(na):
                acc += m.B_act[b, i, a] * st.f_act[b, c, a]
            ws.base_u[b, c, i] = acc
        base_c = ws.base_u[b, c]
        for i in range(nf):
            ws.ubar0[b, c, i] = _dot3(m.Khat_inv, b, i, base_c, 0, nf)
        # interface force for q_{n+1} = 0 without LIM forces
        for k in range(ni):
            acc = m.f_static[b, k]
            for p in range(m.wu_count[k]):
                j = m.wu_cols[k, p]
                acc -= m.C_wu[b, k, j] * hu_v[j] + m.Q[b, k, j] * ws.ubar0[b, c, j]
            for p in range(m.ww_count[k]):
                j = m.ww_cols[k, p]
                acc -= (m.K_ww[b, k, j] * ws.wc[b, c, j, 0] + m.C_ww[b, k, j] * ws.wc[b, c, j, 1]
                        + m.M_ww[b, k, j] * ws.wc[b, c, j, 2])
            ws.fc0[b, c, k] = acc

    # coupled modal matrix
    A = ws.A[b]
    if n_on_total > 0:
        for i in range(n):
            for j in range(n):
                A[i, j] = 0.0
            A[i, i] = m.diag_a[i]
        Hk = ws.Hk[b]
        for c in range(n_cars):
            for k in range(ni):
                if not ws.onb[b, c, k] or m.t_count[k] == 0:
                    continue
                # H_k = sum_l T0[k,l] G_l + T1[k,l] G'_l + T2[k,l] G''_l over coupled l
                h0 = n
                for p in range(m.t_count[k]):
                    l = m.t_cols[k, p]
                    if ws.onb[b, c, l]:
                        h0 = min(h0, m.comp_start[m.iface_comp[l]])
                for j in range(h0, n):
                    Hk[j] = 0.0
                for p in range(m.t_count[k]):
                    l = m.t_cols[k, p]
                    if not ws.onb[b, c, l]:
                        continue
                    t0 = m.T0[b, k, l]
                    t1_ = m.T1[b, k, l]
                    t2 = m.T2[b, k, l]
                    for j in range(m.comp_start[m.iface_comp[l]], n):
                        Hk[j] += (t0 * ws.G[b, c, l, 0, j] + t1_ * ws.G[b, c, l, 1, j]
                                  + t2 * ws.G[b, c, l, 2, j])
                for i in range(m.comp_start[m.iface_comp[k]], n):
                    gi = ws.G[b, c, k, 0, i]
                    for j in range(h0, n):
                        A[i, j] += gi * Hk[j]
        _lu_inplace(A, n)

    # fixed-point iteration on the LIM forces (matrix fixed, right-hand side changes)
    q1 = ws.q1[b]
    u1 = ws.u1[b]
    w1v = ws.w1[b]
    tol = m.lim_tol * m.lim_f0
    iters = 0
    collide = False
    converged = False
    for it in range(m.lim_maxit):
        iters = it + 1
        for j in range(n):
            q1[j] = rhs0[j]
        for c in range(n_cars):
            _car_constant_parts(m, b, st, ws, c)
            for k in range(ni):
                if ws.onb[b, c, k]:
                    f = ws.fc[b, c, k]
                    for j in range(m.comp_start[m.iface_comp[k]], n):
                        q1[j] += ws.G[b, c, k, 0, j] * f
        if n_on_total > 0:
            _lu_solve(A, n, q1)
        else:
            for j in range(n):
                q1[j] /= m.diag_a[j]
        change = 0.0
        collide = False
        for c in range(n_cars):
            _recover_car(m, b, ws, c, q1, u1, w1v, False)
            ch, col = _lim_update(m, b, st, ws, c, u1, w1v, currents, row, lay)
            change = max(change, ch)
            collide = collide or col
        if nm == 0 or change <= tol:
            converged = True
            break
    # the LIM forces stored now belong to (u1, w1); the accepted step used the previous
    # iterate, within the tolerance.
    for c in range(n_cars):
        _recover_car(m, b, ws, c, q1, u1, w1v, True)

    # Newmark update
    for j in range(n):
        qn = q1[j]
        qdd_new = a0 * (qn - q[j]) - a2 * qd[j] - qdd[j]
        qd[j] = a1 * (qn - q[j]) - qd[j]
        qdd[j] = qdd_new
        q[j] = qn
    status = STATUS_OK
    for c in range(n_cars):
        for i in range(nf):
            un = u1[c, i]
            udd_new = a0 * (un - st.u[b, c, i]) - a2 * st.ud[b, c, i] - st.udd[b, c, i]
            st.ud[b, c, i] = a1 * (un - st.u[b, c, i]) - st.ud[b, c, i]
            st.udd[b, c, i] = udd_new
            st.u[b, c, i] = un
            if not np.isfinite(un):
                status = STATUS_NONFINITE
    for j in range(n):
        if not np.isfinite(q[j]):
            status = STATUS_NONFINITE
    st.t[b] = t1

    # outputs
    row[lay.t] = t1
    row[lay.x_front] = xf
    # quasi-static modal response to the static car loads at their current positions
    qs = ws.Hk[b]
    for j in range(n):
        qs[j] = 0.0
    for c in range(n_cars):
        for k in range(ni):
            if ws.onb[b, c, k]:
                f = m.f_static[b, k]
                for j in range(m.comp_start[m.iface_comp[k]], n):
                    qs[j] += ws.G[b, c, k, 0, j] * f
    n_spans = m.midspan.shape[0]
    for s in range(n_spans):
        for d in range(2):
            row[lay.deck_disp + 2 * s + d] = _dot3(m.midspan, s, d, q, 0, n)
            row[lay.deck_acc + 2 * s + d] = _dot3(m.midspan, s, d, qdd, 0, n)
            acc_s = 0.0
            for j in range(n):
                acc_s += m.midspan[s, d, j] * qs[j] / m.omega2[j]
            row[lay.deck_static + 2 * s + d] = acc_s
    n_obs = m.obs_rows.shape[0]
    fk = ws.fk[b]
    for c in range(n_cars):
        for o in range(n_obs):
            acc = 0.0
            for i in range(nf):
                acc += m.obs_rows[o, i] * st.udd[b, c, i]
            row[lay.obs_acc + c * n_obs + o] = acc
        for a in range(na):
            acc = 0.0
            for i in range(nf):
                acc += m.B_act[b, i, a] * st.u[b, c, i]
            row[lay.stroke + c * na + a] = acc
            row[lay.act_force + c * na + a] = st.f_act[b, c, a]
        # interface forces f = fc - (T0 Gq + T1 G'q + T2 G''q)
        for k in range(ni):
            acc = ws.fc[b, c, k]
            for p in range(m.t_count[k]):
                l = m.t_cols[k, p]
                if ws.onb[b, c, l]:
                    acc -= (m.T0[b, k, l] * ws.gq[b, c, l, 0] + m.T1[b, k, l] * ws.gq[b, c, l, 1]
                            + m.T2[b, k, l] * ws.gq[b, c, l, 2])
            fk[k] = acc
        for w in range(nws):
            # a negative index marks a coordinate the vehicle does not have
            fy = fk[m.ws_iface[w, 0]] if m.ws_iface[w, 0] >= 0 else 0.0
            fr = fk[m.ws_iface[w, 1]] if m.ws_iface[w, 1] >= 0 else 0.0
            fz = fk[m.ws_iface[w, 2]]
            P = -fz
            PL = 0.5 * (P - fr / m.half_spacing)
            PR = 0.5 * (P + fr / m.half_spacing)
            j = c * nws + w
            row[lay.wheel_load + 2 * j] = PL
            row[lay.wheel_load + 2 * j + 1] = PR
            row[lay.lateral_force + j] = fy
            # all of H on the flange-side wheel: H > 0 pushes the track to the left
            pf = PL if fy >= 0.0 else PR
            row[lay.qp_flange + j] = abs(fy) / pf if pf > 0.0 else np.inf
            row[lay.qp_prop + j] = abs(fy) / P if P > 0.0 else np.inf
            row[lay.dpp + 2 * j] = (m.P_static[b, w, 0] - PL) / m.P_static[b, w, 0]
            row[lay.dpp + 2 * j + 1] = (m.P_static[b, w, 1] - PR) / m.P_static[b, w, 1]
    row[lay.lim_iters] = iters
    if collide:
        status = STATUS_COLLISION
    if not converged and status == STATUS_OK:
        status = STATUS_LIM_NOT_CONVERGED
    st.status[b] = status


@njit(cache=True)
def _run_one(m, st, ws, b, currents, act_cmd, n_sub, out, lay):
    for k in range(n_sub):
        _substep(m, st, ws, b, currents, act_cmd, out[k], lay)
        if st.status[b] != STATUS_OK:
            return k + 1
    return n_sub


@njit(cache=True)
def step_batch(m, st, ws, currents, act_cmd, n_sub, out, lay, done):
    """Advance every simulation of the batch by ``n_sub`` physics steps, serially.

    currents: (B, n_cars*nm) current factors I/I0; act_cmd: (B, n_cars*na) actuator
    force commands [N]; out: (B, n_sub, width) per-step outputs; done: (B,) steps
    actually taken (fewer when a simulation stopped with a non-OK status).
    """
    for b in range(st.q.shape[0]):
        done[b] = _run_one(m, st, ws, b, currents[b], act_cmd[b], n_sub, out[b], lay)


@njit(cache=True, parallel=True)
def step_batch_parallel(m, st, ws, currents, act_cmd, n_sub, out, lay, done):
    """``step_batch`` with the simulations spread over the CPU cores."""
    for b in prange(st.q.shape[0]):
        done[b] = _run_one(m, st, ws, b, currents[b], act_cmd[b], n_sub, out[b], lay)
