"""The bridge's side of the step: the condensed modal system and its load.

After the cars are condensed onto their interface coordinates, the coupled equations
(paper Eq. 13) at the new time reduce to one system of the size of the modal basis::

    [diag(a0 + a1 c_n + w_n^2) + sum_cars G^T (T0 G + T1 G' + T2 G'')] q = rhs

whose right-hand side is the modal force of Eqs. 15-18: the Newmark history of the modes
(Eq. 11) plus ``G^T f`` of each car's interface forces for ``q_{n+1} = 0`` (the wheelsets'
Eq. 17, the motors' Eq. 18). ``T0``, ``T1``, ``T2`` are constant per car (the interface
impedance on ``w``, ``w'``, ``w''``); only ``G`` changes with the train position.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from limenv.sim.stages._linalg import _dot2, _lu_inplace_from, _lu_solve, _u


@njit(cache=True, inline="always")
def assemble_modal(diag_a, T0, T1, T2, G, onb, comp_start, iface_comp, grp, grp_cols,
                   grp_count, grp_cols2, grp_count2, grp_h0, H4, A):
    """The coupled modal matrix ``A`` (n, n) for the interface shapes ``G`` of the
    coordinates on the bridge (``onb``), then its LU factors in place; from the first mode
    of ``comp_start`` on (the modes before it, which no coordinate touches, keep their
    diagonal ``diag_a``: a viaduct's window, ``limenv.bridge.viaduct``; 0 on a bridge).

    The coordinates go in groups of four that share their mode range (``grp``, -1 pads a
    group; ``grp_h0`` the group's first mode): per group ``H4`` = T0 G + T1 G' + T2 G''
    over the coordinates coupled to it (``grp_cols`` through T0|T1, ``grp_cols2`` through
    the diagonal T2), and ``A += G_k H_k^T`` for the four at once.
    """
    n = diag_a.shape[0]
    n_cars = onb.shape[0]
    j0 = min(min(comp_start[0], comp_start[1]), comp_start[2])  # modes before it: uncoupled
    for i in range(_u(j0), _u(n)):
        for j in range(_u(j0), _u(n)):
            A[i, j] = 0.0
        A[i, i] = diag_a[i]
    for c in range(n_cars):
        for g in range(grp.shape[0]):
            k0 = grp[g, 0]
            k1 = grp[g, 1]
            k2 = grp[g, 2]
            k3 = grp[g, 3]
            o0 = k0 >= 0 and onb[c, k0] != 0
            o1 = k1 >= 0 and onb[c, k1] != 0
            o2 = k2 >= 0 and onb[c, k2] != 0
            o3 = k3 >= 0 and onb[c, k3] != 0
            if not (o0 or o1 or o2 or o3):
                continue
            h0 = grp_h0[g]
            for r in range(4):
                for j in range(_u(h0), _u(n)):
                    H4[r, j] = 0.0
            for p in range(grp_count[g]):
                l = grp_cols[g, p]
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
            for p in range(grp_count2[g]):
                l = grp_cols2[g, p]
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
    _lu_inplace_from(A, j0, n)


@njit(cache=True, inline="always")
def modal_load(rhs0, fc, G, onb, comp_start, iface_comp, q1):
    """The modal right-hand side ``q1 = rhs0 + sum_cars G^T fc`` (paper Eqs. 15-18) of the
    interface forces ``fc`` of the coordinates on the bridge."""
    n = rhs0.shape[0]
    n_cars = onb.shape[0]
    ni = onb.shape[1]
    for j in range(n):
        q1[j] = rhs0[j]
    for c in range(n_cars):
        for k in range(ni):
            if onb[c, k]:
                f = fc[c, k]
                for j in range(_u(comp_start[iface_comp[k]]), _u(n)):
                    q1[j] += G[c, k, 0, j] * f


@njit(cache=True, inline="always")
def modal_solve(A, diag_a, coupled, q1):
    """``q1 <- A^-1 q1`` with the LU factors of ``assemble_modal``, or the diagonal bridge
    matrix ``diag_a`` when no coordinate is on the bridge (``coupled`` false)."""
    n = diag_a.shape[0]
    if coupled:
        _lu_solve(A, n, q1)
    else:
        for j in range(n):
            q1[j] /= diag_a[j]




@njit(cache=True, inline="always")
def modal_solve_from(A, diag_a, coupled, comp_start, q1):
    """``modal_solve`` with the factors of ``assemble_modal`` from the first mode of
    ``comp_start`` on, the modes before it on their diagonal ``diag_a`` (the same
    arithmetic as ``modal_solve`` where that mode is 0)."""
    n = diag_a.shape[0]
    if not coupled:
        for j in range(n):
            q1[j] /= diag_a[j]
        return
    j0 = min(min(comp_start[0], comp_start[1]), comp_start[2])
    for j in range(j0):
        q1[j] /= diag_a[j]
    if j0 == 0:
        _lu_solve(A, n, q1)
        return
    for i in range(j0, n):
        q1[i] -= _dot2(A, i, q1, j0, i)
    for i in range(n - 1, j0 - 1, -1):
        q1[i] = (q1[i] - _dot2(A, i, q1, i + 1, n)) / A[i, i]


# The window of a viaduct of per-span modal groups (limenv.bridge.viaduct). The modal vector
# holds W slots of one span's m modes, slot r the span win_lo + r: every slot's vertical-only
# modes, slot W-1 first, then every slot's other modes, slot W-1 first (``win_cols[r]``). The
# spans the train is on are slots 0 .. n_act - 1, so their modes end each block and each track
# component's coordinates touch a range of modes that ends the vector (``window_range``);
# the rest of the window is at rest. The spans before win_lo are parked, those from
# win_lo + W on at rest.


# positions this close to the next span count as on it (the step's element lookup may round
# them there): the window then holds one slot more, at rest
WINDOW_EDGE = 1e-9  # [m]


@njit(cache=True, inline="always")
def window_fits(xf, front_off, span_len, n_spans, win_lo, n_slots):
    """Whether the span of the train's front coordinate (the last one past the viaduct's
    end) is inside the window."""
    lo = win_lo[0]
    return ((xf - lo * span_len) + front_off + WINDOW_EDGE < n_slots * span_len
            or n_spans - lo <= n_slots)


@njit(cache=True, inline="always")
def window_range(xf, front_off, span_len, n_spans, n_slots, nv, win_lo, grp_vert, n,
                 comp_start, grp_h0):
    """The first mode of each track component (``comp_start``) and of each coordinate
    group (``grp_h0``) over the slots of the spans from the window's first to the one of
    the train's front coordinate; returns the window's start x [m]."""
    lo = win_lo[0]
    xc = (xf - lo * span_len) + front_off + WINDOW_EDGE
    n_act = int(np.floor(xc / span_len)) + 1 if xc >= 0.0 else 1
    if n_act > n_spans - lo:
        n_act = n_spans - lo
    if n_act < 1:
        n_act = 1
    if n_act > n_slots:
        n_act = n_slots
    no = n // n_slots - nv
    comp_start[2] = (n_slots - n_act) * nv
    comp_start[0] = n_slots * nv + (n_slots - n_act) * no
    comp_start[1] = comp_start[0]
    for g in range(grp_h0.shape[0]):
        grp_h0[g] = comp_start[2] if grp_vert[g] else comp_start[0]
    return lo * span_len


@njit(cache=True, inline="always")
def window_park(xf, rear_off, span_len, n_spans, cols, t1, win_lo, q, qd, qdd, park_q,
                park_qd, park_t):
    """Park every span the train's rearmost coordinate has left (``x > (s + 1) L``, so that
    the step just taken loaded it no more and its state is one of free vibration): its
    modes' displacement and velocity go to ``park_q``, ``park_qd`` (time ``park_t``), the
    other slots move down by one and the last one, the span W further on, starts at rest."""
    n_slots = cols.shape[0]
    m = cols.shape[1]
    lo = win_lo[0]
    x_rear = xf + rear_off
    while lo < n_spans and x_rear > (lo + 1) * span_len:
        for i in range(m):
            park_q[lo, i] = q[cols[0, i]]
            park_qd[lo, i] = qd[cols[0, i]]
        for r in range(n_slots - 1):
            for i in range(m):
                j = cols[r, i]
                k = cols[r + 1, i]
                q[j] = q[k]
                qd[j] = qd[k]
                qdd[j] = qdd[k]
        for i in range(m):
            j = cols[n_slots - 1, i]
            q[j] = 0.0
            qd[j] = 0.0
            qdd[j] = 0.0
        park_t[lo] = t1
        lo += 1
    win_lo[0] = lo


@njit(cache=True, inline="always")
def window_outputs(t1, dt, win_lo, cols, mon, R, cdamp, w2, mid, q, qdd, qs, park_q, park_qd,
                   park_t, row, col_disp, col_acc, col_static):
    """Midspan outputs of the monitored spans ``mon``: from their slot's modes inside the
    window (``qs`` the quasi-static modal response of ``deck_outputs``), zero ahead of it
    (at rest); a parked span's modes advanced to ``t1`` by their free-vibration map ``R``
    (one step per step since parking), the acceleration from the free equilibrium
    ``q'' = -c q' - w^2 q``, the quasi-static part zero (no load on it)."""
    lo = win_lo[0]
    n_slots = cols.shape[0]
    m = R.shape[0]
    for k in range(mon.shape[0]):
        s = mon[k]
        if s < lo and park_t[s] < t1 - 0.5 * dt:
            for i in range(m):
                a = park_q[s, i]
                b = park_qd[s, i]
                park_q[s, i] = R[i, 0, 0] * a + R[i, 0, 1] * b
                park_qd[s, i] = R[i, 1, 0] * a + R[i, 1, 1] * b
            park_t[s] = t1
        for d in range(2):
            disp = 0.0
            acc = 0.0
            static = 0.0
            if s < lo:
                for i in range(m):
                    qi = park_q[s, i]
                    disp += mid[d, i] * qi
                    acc += mid[d, i] * (-cdamp[i] * park_qd[s, i] - w2[i] * qi)
            elif s < lo + n_slots:
                for i in range(m):
                    j = cols[s - lo, i]
                    disp += mid[d, i] * q[j]
                    acc += mid[d, i] * qdd[j]
                    static += mid[d, i] * qs[j] / w2[i]
            row[col_disp + 2 * k + d] = disp
            row[col_acc + 2 * k + d] = acc
            row[col_static + 2 * k + d] = static
