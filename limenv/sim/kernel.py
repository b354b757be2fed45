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
    # layout (shared)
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
    fk: np.ndarray  # (B, ni)


def make_workspace(B: int, n: int, n_cars: int, nf: int, ni: int) -> Workspace:
    z = np.zeros
    return Workspace(
        hv=z((B, n)), ha=z((B, n)), rhs0=z((B, n)),
        rslope=z((B, n_cars, ni)),
        G=z((B, n_cars, ni, 3, n)), onb=z((B, n_cars, ni), dtype=np.int64),
        wc=z((B, n_cars, ni, 3)), base_u=z((B, n_cars, nf)), hu_v=z((B, nf)), hu_a=z((B, nf)),
        fc=z((B, n_cars, ni)), ubar=z((B, n_cars, nf)), ubar0=z((B, n_cars, nf)),
        fc0=z((B, n_cars, ni)), A=z((B, n, n)),
        qs=z((B, n)), H4=z((B, 4, n)), q1=z((B, n)), u1=z((B, n_cars, nf)), w1=z((B, n_cars, ni)),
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
#
# The helpers take arrays and scalars only. Passing the model or workspace tuples into a
# helper makes numba count a reference to every array they hold at each call, which costs
# more than the arithmetic of the step.
#
# Loops whose start is not a literal 0 run over unsigned indices (``_u``): numba then emits
# no test for negative (wrap-around) indices, and LLVM vectorizes the element-wise loops.
# The results are the same bit for bit.

_u = np.uint64
_U1 = np.uint64(1)
_U2 = np.uint64(2)
_U3 = np.uint64(3)
_U4 = np.uint64(4)


@njit(cache=True, inline="always")
def _shape_into(shape, elem_len, n_elem, x, comp, start, G, c, k):
    """Track-line mode shape of component ``comp`` and its x-derivatives at ``x`` ->
    G[c, k, deriv, mode] for modes ``start..n-1`` (the others have no amplitude there)."""
    e = int(x / elem_len)
    if e >= n_elem:
        e = n_elem - 1
    if e < 0:
        e = 0
    s = x - e * elem_len
    s2 = s * s
    n = shape.shape[3]
    for j in range(_u(start), _u(n)):
        c0 = shape[e, comp, 0, j]
        c1 = shape[e, comp, 1, j]
        c2 = shape[e, comp, 2, j]
        c3 = shape[e, comp, 3, j]
        G[c, k, 0, j] = c0 + c1 * s + c2 * s2 + c3 * s2 * s
        G[c, k, 1, j] = c1 + 2.0 * c2 * s + 3.0 * c3 * s2
        G[c, k, 2, j] = 2.0 * c2 + 6.0 * c3 * s


@njit(cache=True, inline="always")
def _irr_weights(n, x0, dx, x):
    """Grid interval ``i`` of ``x`` in an irregularity table of ``n`` points and the
    cubic Hermite weights (h00, h10, h01, h11) and the linear weight ``s`` there."""
    p = (x - x0) / dx
    i = int(np.floor(p))
    if i < 0:
        i = 0
        p = 0.0
    if i > n - 2:
        i = n - 2
        p = float(n - 1)
    s = p - i
    s2 = s * s
    s3 = s2 * s
    return i, s, 2 * s3 - 3 * s2 + 1, s3 - 2 * s2 + s, -2 * s3 + 3 * s2, s3 - s2


@njit(cache=True, inline="always")
def _irr_eval(irr, dx, i, s, h00, h10, h01, h11, comp, v):
    """Irregularity of one component with the weights of ``_irr_weights``: (value, d/dt,
    d2/dt2) at speed v. Cubic Hermite of (value, slope) for the value, of (slope,
    curvature) for the slope, linear for the curvature."""
    f0 = irr[i, comp, 0]
    f1 = irr[i + 1, comp, 0]
    d0 = irr[i, comp, 1]
    d1 = irr[i + 1, comp, 1]
    e0 = irr[i, comp, 2]
    e1 = irr[i + 1, comp, 2]
    val = h00 * f0 + h10 * dx * d0 + h01 * f1 + h11 * dx * d1
    slope = h00 * d0 + h10 * dx * e0 + h01 * d1 + h11 * dx * e1
    curv = (1.0 - s) * e0 + s * e1
    return val, v * slope, v * v * curv  # dr/dt = v dr/dx, d2r/dt2 = v^2 d2r/dx2


# Dot products sum X[..., j] y[j] for j in [start, stop) over a row of a 2-D, 3-D or 4-D
# array given by its leading indices, with four independent partial sums: a fixed summation order, reproducible bit for bit, that does not
# wait on one add chain. Indexing in place creates no views in the inner loops.
@njit(cache=True, inline="always")
def _dot2(X, i, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = _u(start)
    end = _u(stop)
    while j + _U3 < end:
        s0 += X[i, j] * y[j]
        s1 += X[i, j + _U1] * y[j + _U1]
        s2 += X[i, j + _U2] * y[j + _U2]
        s3 += X[i, j + _U3] * y[j + _U3]
        j += _U4
    while j < end:
        s0 += X[i, j] * y[j]
        j += _U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _dot3(X, i0, i1, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = _u(start)
    end = _u(stop)
    while j + _U3 < end:
        s0 += X[i0, i1, j] * y[j]
        s1 += X[i0, i1, j + _U1] * y[j + _U1]
        s2 += X[i0, i1, j + _U2] * y[j + _U2]
        s3 += X[i0, i1, j + _U3] * y[j + _U3]
        j += _U4
    while j < end:
        s0 += X[i0, i1, j] * y[j]
        j += _U1
    return (s0 + s1) + (s2 + s3)


@njit(cache=True, inline="always")
def _dot4(X, i0, i1, i2, y, start, stop):
    s0 = 0.0
    s1 = 0.0
    s2 = 0.0
    s3 = 0.0
    j = _u(start)
    end = _u(stop)
    while j + _U3 < end:
        s0 += X[i0, i1, i2, j] * y[j]
        s1 += X[i0, i1, i2, j + _U1] * y[j + _U1]
        s2 += X[i0, i1, i2, j + _U2] * y[j + _U2]
        s3 += X[i0, i1, i2, j + _U3] * y[j + _U3]
        j += _U4
    while j < end:
        s0 += X[i0, i1, i2, j] * y[j]
        j += _U1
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
                for j in range(_u(k + 1), _u(n)):
                    A[i, j] -= lik * A[k, j]


@njit(cache=True)
def _lu_solve(A, n, b):
    for i in range(n):
        b[i] -= _dot2(A, i, b, 0, i)
    for i in range(n - 1, -1, -1):
        b[i] = (b[i] - _dot2(A, i, b, i + 1, n)) / A[i, i]


@njit(cache=True, nogil=True)
def _advance(m, st, ws, b, currents, act_cmd, n_sub, out, lay):
    """Advance simulation ``b`` by up to ``n_sub`` physics steps, writing the outputs of
    step k into ``out[k]``; returns the steps taken (fewer when the status turns non-OK)."""
    n = m.diag_a.shape[0]
    n_cars = st.u.shape[1]
    nf = st.u.shape[2]
    ni = m.iface_comp.shape[0]
    na = m.B_act.shape[2]
    nm = m.motor_dofs.shape[0]
    nws = m.ws_iface.shape[0]
    n_elem = m.shape.shape[0]
    n_spans = m.midspan.shape[0]
    n_obs = m.obs_rows.shape[0]
    v = m.speed[b]
    a0 = m.a0
    a1 = m.a1
    a2 = m.a2
    comp_start = m.comp_start
    iface_comp = m.iface_comp
    motor_dofs = m.motor_dofs
    motor_iface = m.motor_iface
    tol = m.lim_tol * m.lim_f0
    # this simulation's arrays
    q = st.q[b]
    qd = st.qd[b]
    qdd = st.qdd[b]
    u = st.u[b]
    ud = st.ud[b]
    udd = st.udd[b]
    f_act = st.f_act[b]
    lim_u = st.lim_u[b]
    lim_w = st.lim_w[b]
    hv = ws.hv[b]
    ha = ws.ha[b]
    rhs0 = ws.rhs0[b]
    rslope = ws.rslope[b]
    G = ws.G[b]
    onb = ws.onb[b]
    wc = ws.wc[b]
    base_u = ws.base_u[b]
    hu_v = ws.hu_v[b]
    hu_a = ws.hu_a[b]
    fc = ws.fc[b]
    ubar = ws.ubar[b]
    ubar0 = ws.ubar0[b]
    fc0 = ws.fc0[b]
    A = ws.A[b]
    qs = ws.qs[b]
    H4 = ws.H4[b]
    q1 = ws.q1[b]
    u1 = ws.u1[b]
    w1v = ws.w1[b]
    gq = ws.gq[b]
    fk = ws.fk[b]
    Kinv = m.Khat_inv[b]
    Mc = m.M[b]
    Cc = m.C[b]
    K_uw = m.K_uw[b]
    C_uw = m.C_uw[b]
    P_K = m.P_K[b]
    P_C = m.P_C[b]
    Qc = m.Q[b]
    QKB = m.QKB[b]
    KB = m.KB[b]
    C_wu = m.C_wu[b]
    K_ww = m.K_ww[b]
    C_ww = m.C_ww[b]
    M_ww = m.M_ww[b]
    T0 = m.T0[b]
    T1 = m.T1[b]
    T2 = m.T2[b]
    f_static = m.f_static[b]
    B_act = m.B_act[b]
    P_static = m.P_static[b]
    irr = m.irr[b]
    irr_x0 = m.irr_x0[b]
    n_irr = irr.shape[0]

    for step in range(n_sub):
        row = out[step]
        t1 = st.t[b] + m.dt
        xf = m.x_front0[b] + v * t1
        for j in range(n):
            hv[j] = -a1 * q[j] - qd[j]
            ha[j] = -a0 * q[j] - a2 * qd[j] - qdd[j]
            rhs0[j] = -ha[j] - m.cdamp[j] * hv[j]
        n_on_total = 0
        for c in range(n_cars):
            for a in range(na):
                f_act[c, a] += (act_cmd[c * na + a] - f_act[c, a]) * m.lag_coef
            xc = xf + m.car_off[c]
            x_w = np.nan  # position of the irregularity weights (shared by a wheelset's DOF)
            iw = 0
            sw = 0.0
            h00 = 0.0
            h10 = 0.0
            h01 = 0.0
            h11 = 0.0
            for k in range(ni):
                xk = xc + m.iface_off[k]
                comp = iface_comp[k]
                j0 = comp_start[comp]
                if 0.0 <= xk <= m.bridge_len:
                    onb[c, k] = 1
                    n_on_total += 1
                    _shape_into(m.shape, m.elem_len, n_elem, xk, comp, j0, G, c, k)
                else:
                    onb[c, k] = 0
                if m.iface_irr[k]:
                    if xk != x_w:
                        x_w = xk
                        iw, sw, h00, h10, h01, h11 = _irr_weights(n_irr, irr_x0, m.irr_dx, xk)
                    r0, r1, r2 = _irr_eval(irr, m.irr_dx, iw, sw, h00, h10, h01, h11, comp, v)
                else:
                    r0 = 0.0
                    r1 = 0.0
                    r2 = 0.0
                rslope[c, k] = r1 / v
                # parts of w, w', w'' that do not depend on q_{n+1}
                if onb[c, k]:
                    r1 += _dot4(G, c, k, 0, hv, j0, n)
                    r2 += _dot4(G, c, k, 0, ha, j0, n) + 2.0 * v * _dot4(G, c, k, 1, hv, j0, n)
                wc[c, k, 0] = r0
                wc[c, k, 1] = r1
                wc[c, k, 2] = r2
            # the car's right-hand side without LIM forces: Newmark history + track input
            for j in range(nf):
                hu_v[j] = -a1 * u[c, j] - ud[c, j]
                hu_a[j] = -a0 * u[c, j] - a2 * ud[c, j] - udd[c, j]
            for i in range(nf):
                acc = 0.0
                for p in range(m.uu_count[i]):
                    j = m.uu_cols[i, p]
                    acc -= Mc[i, j] * hu_a[j] + Cc[i, j] * hu_v[j]
                for p in range(m.uw_count[i]):
                    k = m.uw_cols[i, p]
                    acc -= K_uw[i, k] * wc[c, k, 0] + C_uw[i, k] * wc[c, k, 1]
                for a in range(na):
                    acc += B_act[i, a] * f_act[c, a]
                base_u[c, i] = acc
            base_c = base_u[c]
            for i in range(nf):
                ubar0[c, i] = _dot2(Kinv, i, base_c, 0, nf)
            # interface force for q_{n+1} = 0 without LIM forces
            for k in range(ni):
                acc = f_static[k]
                for p in range(m.wu_count[k]):
                    j = m.wu_cols[k, p]
                    acc -= C_wu[k, j] * hu_v[j] + Qc[k, j] * ubar0[c, j]
                for p in range(m.ww_count[k]):
                    j = m.ww_cols[k, p]
                    acc -= (K_ww[k, j] * wc[c, j, 0] + C_ww[k, j] * wc[c, j, 1]
                            + M_ww[k, j] * wc[c, j, 2])
                fc0[c, k] = acc

        # coupled modal matrix
        if n_on_total > 0:
            for i in range(n):
                for j in range(n):
                    A[i, j] = 0.0
                A[i, i] = m.diag_a[i]
            for c in range(n_cars):
                for g in range(m.grp.shape[0]):
                    # A += sum over the group's coordinates k on the bridge of G_k H_k^T,
                    # H_k = sum_l T0[k,l] G_l + T1[k,l] G'_l + T2[k,l] G''_l, four at a time
                    k0 = m.grp[g, 0]
                    k1 = m.grp[g, 1]
                    k2 = m.grp[g, 2]
                    k3 = m.grp[g, 3]
                    o0 = k0 >= 0 and onb[c, k0] != 0
                    o1 = k1 >= 0 and onb[c, k1] != 0
                    o2 = k2 >= 0 and onb[c, k2] != 0
                    o3 = k3 >= 0 and onb[c, k3] != 0
                    if not (o0 or o1 or o2 or o3):
                        continue
                    h0 = m.grp_h0[g]
                    for r in range(4):
                        for j in range(_u(h0), _u(n)):
                            H4[r, j] = 0.0
                    for p in range(m.grp_count[g]):
                        l = m.grp_cols[g, p]
                        if not onb[c, l]:
                            continue
                        e0 = T0[k0, l] if o0 else 0.0
                        e1 = T0[k1, l] if o1 else 0.0
                        e2 = T0[k2, l] if o2 else 0.0
                        e3 = T0[k3, l] if o3 else 0.0
                        f0 = T1[k0, l] if o0 else 0.0
                        f1 = T1[k1, l] if o1 else 0.0
                        f2 = T1[k2, l] if o2 else 0.0
                        f3 = T1[k3, l] if o3 else 0.0
                        for j in range(_u(comp_start[iface_comp[l]]), _u(n)):
                            x0 = G[c, l, 0, j]
                            x1 = G[c, l, 1, j]
                            H4[0, j] += e0 * x0 + f0 * x1
                            H4[1, j] += e1 * x0 + f1 * x1
                            H4[2, j] += e2 * x0 + f2 * x1
                            H4[3, j] += e3 * x0 + f3 * x1
                    for p in range(m.grp_count2[g]):
                        l = m.grp_cols2[g, p]
                        if not onb[c, l]:
                            continue
                        e0 = T2[k0, l] if o0 else 0.0
                        e1 = T2[k1, l] if o1 else 0.0
                        e2 = T2[k2, l] if o2 else 0.0
                        e3 = T2[k3, l] if o3 else 0.0
                        for j in range(_u(comp_start[iface_comp[l]]), _u(n)):
                            x2 = G[c, l, 2, j]
                            H4[0, j] += e0 * x2
                            H4[1, j] += e1 * x2
                            H4[2, j] += e2 * x2
                            H4[3, j] += e3 * x2
                    i0 = comp_start[iface_comp[max(max(k0, k1), max(k2, k3))]]
                    for i in range(_u(i0), _u(n)):
                        g0 = G[c, k0, 0, i] if o0 else 0.0
                        g1 = G[c, k1, 0, i] if o1 else 0.0
                        g2 = G[c, k2, 0, i] if o2 else 0.0
                        g3 = G[c, k3, 0, i] if o3 else 0.0
                        for j in range(_u(h0), _u(n)):
                            A[i, j] += (g0 * H4[0, j] + g1 * H4[1, j]) + (g2 * H4[2, j]
                                                                        + g3 * H4[3, j])
            _lu_inplace(A, n)

        # fixed-point iteration on the LIM forces (matrix fixed, right-hand side changes)
        iters = 0
        converged = False
        while True:
            iters += 1
            for j in range(n):
                q1[j] = rhs0[j]
            for c in range(n_cars):
                # ubar, fc: the car's DOF and interface forces for q_{n+1} = 0 with the
                # current LIM forces (through the motor columns of Khat_inv, Q Khat_inv)
                for i in range(nf):
                    ubar[c, i] = ubar0[c, i]
                for i in range(ni):
                    fc[c, i] = fc0[c, i]
                for k in range(nm):
                    for j in range(3):
                        f = lim_u[c, k, j]
                        for i in range(nf):
                            ubar[c, i] += KB[k, j, i] * f
                        for i in range(ni):
                            fc[c, i] -= QKB[k, j, i] * f
                for k in range(nm):
                    fc[c, motor_iface[k, 0]] += lim_w[c, k, 0] - m.lim_f0
                    fc[c, motor_iface[k, 1]] += lim_w[c, k, 1]
                for k in range(ni):
                    if onb[c, k]:
                        f = fc[c, k]
                        for j in range(_u(comp_start[iface_comp[k]]), _u(n)):
                            q1[j] += G[c, k, 0, j] * f
            if n_on_total > 0:
                _lu_solve(A, n, q1)
            else:
                for j in range(n):
                    q1[j] /= m.diag_a[j]
            change = 0.0
            collide = False
            for c in range(n_cars):
                # interface displacements w = G q + wc and the car DOF for the solution q1,
                # u = ubar - P_K w_q - P_C w_q' (w_q, w_q' the parts through q1, 0 off the
                # bridge)
                for i in range(nf):
                    u1[c, i] = ubar[c, i]
                for k in range(ni):
                    if onb[c, k]:
                        j0 = comp_start[iface_comp[k]]
                        g0 = _dot4(G, c, k, 0, q1, j0, n)
                        g1 = _dot4(G, c, k, 1, q1, j0, n)
                        gq[c, k, 0] = g0
                        gq[c, k, 1] = g1
                        wv = a1 * g0 + v * g1
                        for i in range(nf):
                            u1[c, i] -= P_K[k, i] * g0 + P_C[k, i] * wv
                    else:
                        gq[c, k, 0] = 0.0
                        gq[c, k, 1] = 0.0
                        gq[c, k, 2] = 0.0
                    w1v[c, k] = gq[c, k, 0] + wc[c, k, 0]
                # LIM forces of the car's motors for (u1, w1)
                for k in range(nm):
                    pz = motor_iface[k, 0]
                    dz = u1[c, motor_dofs[k, 0]] - w1v[c, pz]  # paper Eq. 2
                    # nose-down pitch closes the gap ahead; the plate tilts with the deck
                    # (and the track)
                    plate_slope = gq[c, pz, 1] + rslope[c, pz]
                    slope_x = -u1[c, motor_dofs[k, 2]] - plate_slope
                    slope_y = u1[c, motor_dofs[k, 1]] - w1v[c, motor_iface[k, 1]]
                    cf = currents[c * nm + k]
                    res = lim_force(dz, slope_x, slope_y, cf * cf, m.lim_params)
                    F = res[0]
                    My = res[1]
                    Mx = res[2]
                    gmin = (m.lim_z0 + dz - abs(slope_x) * m.lim_half_len
                            - abs(slope_y) * m.lim_half_wid)
                    if gmin <= m.min_clearance:
                        collide = True
                    # on the bogie: attraction F downwards (beyond the static F0), roll -Mx,
                    # pitch +My
                    nu0 = -(F - m.lim_f0)
                    nu1 = -Mx
                    nu2 = My
                    dch = abs(nu0 - lim_u[c, k, 0])
                    dch = max(dch, abs(nu1 - lim_u[c, k, 1]) / m.lim_half_wid)
                    dch = max(dch, abs(nu2 - lim_u[c, k, 2]) / m.lim_half_len)
                    change = max(change, dch)
                    lim_u[c, k, 0] = nu0
                    lim_u[c, k, 1] = nu1
                    lim_u[c, k, 2] = nu2
                    lim_w[c, k, 0] = F
                    lim_w[c, k, 1] = Mx
                    jm = c * nm + k
                    row[lay.gap + jm] = m.lim_z0 + dz
                    row[lay.gap_min + jm] = gmin
                    row[lay.lim_force + jm] = F
            # the LIM forces stored now belong to (u1, w1); the accepted step used the
            # previous iterate, within the tolerance
            if nm == 0 or change <= tol:
                converged = True
                break
            if iters >= m.lim_maxit:
                break
        # G'' q of the accepted solution, for the interface forces
        for c in range(n_cars):
            for k in range(ni):
                if onb[c, k]:
                    gq[c, k, 2] = _dot4(G, c, k, 2, q1, comp_start[iface_comp[k]], n)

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
                udd_new = a0 * (un - u[c, i]) - a2 * ud[c, i] - udd[c, i]
                ud[c, i] = a1 * (un - u[c, i]) - ud[c, i]
                udd[c, i] = udd_new
                u[c, i] = un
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
        for j in range(n):
            qs[j] = 0.0
        for c in range(n_cars):
            for k in range(ni):
                if onb[c, k]:
                    f = f_static[k]
                    for j in range(_u(comp_start[iface_comp[k]]), _u(n)):
                        qs[j] += G[c, k, 0, j] * f
        for s in range(n_spans):
            for d in range(2):
                row[lay.deck_disp + 2 * s + d] = _dot3(m.midspan, s, d, q, 0, n)
                row[lay.deck_acc + 2 * s + d] = _dot3(m.midspan, s, d, qdd, 0, n)
                acc_s = 0.0
                for j in range(n):
                    acc_s += m.midspan[s, d, j] * qs[j] / m.omega2[j]
                row[lay.deck_static + 2 * s + d] = acc_s
        for c in range(n_cars):
            for o in range(n_obs):
                acc = 0.0
                for i in range(nf):
                    acc += m.obs_rows[o, i] * udd[c, i]
                row[lay.obs_acc + c * n_obs + o] = acc
            for a in range(na):
                acc = 0.0
                for i in range(nf):
                    acc += B_act[i, a] * u[c, i]
                row[lay.stroke + c * na + a] = acc
                row[lay.act_force + c * na + a] = f_act[c, a]
            # interface forces f = fc - (T0 Gq + T1 G'q + T2 G''q)
            for k in range(ni):
                acc = fc[c, k]
                for p in range(m.t_count[k]):
                    l = m.t_cols[k, p]
                    if onb[c, l]:
                        acc -= T0[k, l] * gq[c, l, 0] + T1[k, l] * gq[c, l, 1]
                for p in range(m.t2_count[k]):
                    l = m.t2_cols[k, p]
                    if onb[c, l]:
                        acc -= T2[k, l] * gq[c, l, 2]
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
                row[lay.dpp + 2 * j] = (P_static[w, 0] - PL) / P_static[w, 0]
                row[lay.dpp + 2 * j + 1] = (P_static[w, 1] - PR) / P_static[w, 1]
        row[lay.lim_iters] = iters
        if collide:
            status = STATUS_COLLISION
        if not converged and status == STATUS_OK:
            status = STATUS_LIM_NOT_CONVERGED
        st.status[b] = status
        if status != STATUS_OK:
            return step + 1
    return n_sub


@njit(cache=True, nogil=True)
def step_batch(m, st, ws, currents, act_cmd, n_sub, out, lay, done):
    """Advance every simulation of the batch by ``n_sub`` physics steps, serially (without
    holding the GIL, so that other Python threads, e.g. a recorder's sender, run meanwhile).

    currents: (B, n_cars*nm) current factors I/I0; act_cmd: (B, n_cars*na) actuator
    force commands [N]; out: (B, n_sub, width) per-step outputs; done: (B,) steps
    actually taken (fewer when a simulation stopped with a non-OK status).
    """
    for b in range(st.q.shape[0]):
        done[b] = _advance(m, st, ws, b, currents[b], act_cmd[b], n_sub, out[b], lay)


@njit(cache=True, parallel=True, nogil=True)
def step_batch_parallel(m, st, ws, currents, act_cmd, n_sub, out, lay, done):
    """``step_batch`` with the simulations spread over the CPU cores."""
    for b in prange(st.q.shape[0]):
        done[b] = _advance(m, st, ws, b, currents[b], act_cmd[b], n_sub, out[b], lay)
