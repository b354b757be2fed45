"""The cars' side of the step: actuator forces, the condensed right-hand side of each car,
and the car DOF recovered from a modal solution.

A car's free DOF ``u`` (paper Eq. 4) couple to the track only through its interface
coordinates ``w`` (Eq. 5 for the wheelsets' suspension forces on the bogies, the LIM forces
of Eq. 9 through the motor DOF). With Newmark's ``u' = a1 u + hu_v``, ``u'' = a0 u + hu_a``
the car equation at the new time reads ``Khat u = base - K_uw w_q - C_uw w_q'`` with
``Khat = K + a0 M + a1 C`` factorised once (``Khat_inv``) and ``w_q``, ``w_q'`` the parts of
``w``, ``w'`` through ``q_{n+1}``; so ``u = ubar - P_K w_q - P_C w_q'`` with
``ubar = Khat_inv base`` the car's DOF for ``q_{n+1} = 0``.
"""

from __future__ import annotations

from numba import njit

from limenv.sim.stages._linalg import _dot2, _dot4


@njit(cache=True, inline="always")
def actuator_lag(act_cmd, lag_coef, f_act):
    """Actuator forces ``f_act`` (n_cars, na) after one step of the first-order lag towards
    the commands ``act_cmd`` (n_cars*na): ``f += (cmd - f) (1 - exp(-dt/tau))``."""
    n_cars = f_act.shape[0]
    na = f_act.shape[1]
    for c in range(n_cars):
        for a in range(na):
            f_act[c, a] += (act_cmd[c * na + a] - f_act[c, a]) * lag_coef


@njit(cache=True, inline="always")
def car_rhs(u, ud, udd, f_act, wc, a0, a1, a2, car, patterns, hu_v, hu_a, base_u, ubar0, fc0):
    """Right-hand side of each car without LIM forces (paper Eqs. 4-5) and what it implies
    for ``q_{n+1} = 0``.

    ``base_u`` = -M hu_a - C hu_v - K_uw wc - C_uw wc' + B_act f_act (Newmark history, the
    track input ``wc`` of ``track_input``, the actuator forces); ``ubar0 = Khat_inv base_u``;
    ``fc0`` the force of the car on its interface coordinates (the wheelset equilibrium of
    Eq. 8 and the plate reaction), ``f_static - Q ubar0 - C_wu hu_v - K_ww wc - C_ww wc' -
    M_ww wc''`` with ``Q = K_wu + a1 C_wu``. The matrices are visited through their nonzero
    ``patterns`` (count, columns per row) of M|C, K_uw|C_uw, Q|C_wu, K_ww|C_ww|M_ww.
    ``car`` holds the passage's matrices (``M``, ``C``, ``K_uw``, ``C_uw``, ``B_act``,
    ``Khat_inv``, ``Q``, ``C_wu``, ``K_ww``, ``C_ww``, ``M_ww``, ``f_static``: the
    ``PassageModel`` fields of one passage); ``hu_v``, ``hu_a`` (nf) are scratch.
    """
    M, C, K_uw, C_uw, B_act, Khat_inv = car.M, car.C, car.K_uw, car.C_uw, car.B_act, car.Khat_inv
    Q, C_wu, K_ww, C_ww, M_ww, f_static = car.Q, car.C_wu, car.K_ww, car.C_ww, car.M_ww, car.f_static
    uu_count, uu_cols, uw_count, uw_cols, wu_count, wu_cols, ww_count, ww_cols = patterns
    n_cars = u.shape[0]
    nf = u.shape[1]
    ni = f_static.shape[0]
    na = B_act.shape[1]
    for c in range(n_cars):
        for j in range(nf):
            hu_v[j] = -a1 * u[c, j] - ud[c, j]
            hu_a[j] = -a0 * u[c, j] - a2 * ud[c, j] - udd[c, j]
        for i in range(nf):
            acc = 0.0
            for p in range(uu_count[i]):
                j = uu_cols[i, p]
                acc -= M[i, j] * hu_a[j] + C[i, j] * hu_v[j]
            for p in range(uw_count[i]):
                k = uw_cols[i, p]
                acc -= K_uw[i, k] * wc[c, k, 0] + C_uw[i, k] * wc[c, k, 1]
            for a in range(na):
                acc += B_act[i, a] * f_act[c, a]
            base_u[c, i] = acc
        base_c = base_u[c]
        for i in range(nf):
            ubar0[c, i] = _dot2(Khat_inv, i, base_c, 0, nf)
        for k in range(ni):
            acc = f_static[k]
            for p in range(wu_count[k]):
                j = wu_cols[k, p]
                acc -= C_wu[k, j] * hu_v[j] + Q[k, j] * ubar0[c, j]
            for p in range(ww_count[k]):
                j = ww_cols[k, p]
                acc -= (K_ww[k, j] * wc[c, j, 0] + C_ww[k, j] * wc[c, j, 1]
                        + M_ww[k, j] * wc[c, j, 2])
            fc0[c, k] = acc


@njit(cache=True, inline="always")
def apply_lim_forces(ubar0, fc0, lim_u, lim_w, lim_f0, KB, QKB, motor_iface, ubar, fc):
    """``ubar``, ``fc``: the car DOF and interface forces for ``q_{n+1} = 0`` with the LIM
    forces of the current iterate (paper Eq. 9): on the bogie ``lim_u`` (dF_z beyond the
    static force, M_roll, M_pitch) through the motor columns ``KB`` of ``Khat_inv`` and
    ``QKB`` of ``Q Khat_inv``; on the plate ``lim_w`` (F_z beyond the design force ``lim_f0``
    in the static load, M_roll) directly."""
    n_cars = ubar.shape[0]
    nf = ubar.shape[1]
    ni = fc.shape[1]
    nm = lim_u.shape[1]
    for c in range(n_cars):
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
            fc[c, motor_iface[k, 0]] += lim_w[c, k, 0] - lim_f0
            fc[c, motor_iface[k, 1]] += lim_w[c, k, 1]


@njit(cache=True, inline="always")
def car_response(q1, v, a1, ubar, wc, G, onb, comp_start, iface_comp, P_K, P_C, u1, gq, w1):
    """The car DOF ``u1 = ubar - P_K w_q - P_C w_q'`` for the modal solution ``q1``, with
    ``w_q = G q1`` and ``w_q' = a1 G q1 + v G' q1`` (0 off the bridge); also ``gq`` (G q1,
    G' q1; the third entry is set by ``interface_forces``) and the interface displacements
    ``w1 = G q1 + wc`` (paper Eq. 12)."""
    n_cars = u1.shape[0]
    nf = u1.shape[1]
    ni = onb.shape[1]
    n = q1.shape[0]
    for c in range(n_cars):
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
            w1[c, k] = gq[c, k, 0] + wc[c, k, 0]
