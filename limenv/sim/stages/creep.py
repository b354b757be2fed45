"""Creep contact in the step (``contact="creep"``, limenv.vehicle.creep_car).

Each guided wheelset ``w`` has two contact rows over the car DOF (``cr_rows``, their
nonzeros ``cr_cols``, ``cr_vals``): its lateral displacement at the contacts
(``y_w + r0 phi_w``) and its yaw. Relative to the track::

    y    = rows[2w] . u - w_y               (w_y the wheelset's lateral interface coordinate)
    psi  = rows[2w+1] . u - dr_y/dx - dY/dx (alignment and deck lateral slopes)
    y'   = rows[2w] . u' - w_y',   psi' = rows[2w+1] . u'

with ``u' = a1 (u_{n+1} - u_n) - u'_n`` (Newmark). On a curve the coordinates are in the
track-following frame and the creepages carry the curvature ``kappa`` at the wheelset
(``kin``'s last entry; ``limenv.vehicle.guidance.wheelset_guidance_curved``). The guidance forces of both wheels
(``limenv.vehicle.guidance.wheelset_guidance``) use the Hertz forces of the current iterate
as normal loads, Kalker's coefficients scaled from the static loads as ``(P/P0)^(2/3)``
(f11, f22), ``P/P0`` (f23), ``(P/P0)^(4/3)`` (f33). The car matrices hold the linear creep
damping ``c_y, c_psi`` at the static loads; the rest,

    E_y = F_y + c_y y',   E_psi = M_z + c_psi psi',

acts on the car through the rows (on the wheelset, with the roll moment of a force at the
rail head) and, reversed, on the deck through ``w_y``. It is updated in the step's loop by
quasi-Newton steps per wheelset, ``E <- E - J (E - E(u))`` with the constant
``J = (I - D S)^-1``: ``D`` the derivative of ``E`` in ``(y, psi)`` at the centred state
(the coupling terms ``f22 psi`` and ``b f11 dr/(2 r0)``, the gravitational stiffness, and the
creep damping the static spin creepage already saturates by a few per cent, times ``a1``
through Newmark's ``y' = a1 y + ...``) and ``S`` the wheelset's compliance
``n_i Khat^-1 n_j`` (the deck's share neglected). What saturation, the flange and the
varying loads add converges at the fixed point's rate. On a curve (``kappa != 0`` at the
wheelset) or on the flange (``|y|`` beyond the flangeway) the angle of attack saturates the
creep forces, which then lose most of the creep damping the centred ``D`` counts on (with
it the update contracted by only about 0.2 a pass): there ``D`` is the law's tangent at the
step's first such iterate (``iterate_tangent``: forward differences, saturation, flange and
contact angles included), kept for the step's later passes. Straight track off the flange
keeps the centred ``J``, bit for bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from limenv.sim.stages.contact import apply_contact_forces
from limenv.vehicle.guidance import wheelset_guidance_curved


@njit(cache=True, inline="always")
def apply_creep_forces(cr_f, cr_KB, cr_QKB, ws_iface, ubar, fc):
    """Add the creep forces ``cr_f`` (n_cars, 2 n_ws: E_y, E_psi per wheelset) of the
    current iterate to the car DOF ``ubar`` (``cr_KB = Khat_inv n``) and the interface
    forces ``fc`` (``cr_QKB = Q Khat_inv n``, and the lateral reaction on the deck)."""
    apply_contact_forces(cr_f, cr_KB, cr_QKB, ubar, fc)
    for c in range(cr_f.shape[0]):
        for w in range(cr_f.shape[1] // 2):
            fc[c, ws_iface[w, 0]] -= cr_f[c, 2 * w]


@njit(cache=True, inline="always")
def _row_dot(cols, vals, k, x):
    """Row ``k`` of the sparse rows (``cols``, ``vals``: its nonzeros, padded with zeros)
    times ``x``."""
    acc = 0.0
    for p in range(cols.shape[1]):
        acc += vals[k, p] * x[cols[k, p]]
    return acc


@njit(cache=True, inline="always")
def _scaled(coef, P, P0, out):
    """Kalker's coefficients ``coef`` (4,) at the static load ``P0`` scaled to ``P``."""
    if P <= 0.0:
        for j in range(4):
            out[j] = 0.0
        return
    s = P / P0
    s23 = np.cbrt(s) ** 2
    out[0] = coef[0] * s23
    out[1] = coef[1] * s23
    out[2] = coef[2] * s
    out[3] = coef[3] * s23 * s23


TANGENT_STEP = 1e-7  # [m, rad] forward difference of the law's tangent at an iterate


@njit(cache=True, inline="always")
def iterate_tangent(y, psi, yd, pd, v, a1, fy, mz, cs, PL, PR, coef_l, coef_r, kappa, damp):
    """``D = d(E_y, E_psi) / d(y, psi)`` of the guidance law at the iterate (``fy, mz`` the
    law there) with Newmark's ``y' = a1 y + ...``: forward differences along ``(y, y') +=
    (h, a1 h)`` and ``(psi, psi') += (h, a1 h)`` (saturation, flange, contact angles at the
    iterate), the linear creep damping ``damp`` (``E = F + c y'``) added as ``a1 c``.
    Returns ``D`` row-major (d00, d01, d10, d11)."""
    h = TANGENT_STEP
    fy1, mz1, _, _ = wheelset_guidance_curved(
        y + h, psi, yd + a1 * h, pd, v, cs.r0, cs.b, PL, PR, coef_l, coef_r, cs.mu, cs.clear,
        cs.kf, cs.y0, cs.dy, cs.table, kappa)
    fy2, mz2, _, _ = wheelset_guidance_curved(
        y, psi + h, yd, pd + a1 * h, v, cs.r0, cs.b, PL, PR, coef_l, coef_r, cs.mu, cs.clear,
        cs.kf, cs.y0, cs.dy, cs.table, kappa)
    return ((fy1 - fy) / h + a1 * damp[0], (fy2 - fy) / h,
            (mz1 - mz) / h, (mz2 - mz) / h + a1 * damp[1])


@njit(cache=True, inline="always")
def iterate_update(y, psi, yd, pd, v, a1, fy, mz, cs, PL, PR, coef_l, coef_r, kappa, damp, S):
    """``(I - D S)^-1`` (row-major) of the quasi-Newton update with ``D`` the law's tangent
    at the iterate (``iterate_tangent``) and ``S`` (2, 2) the wheelset's compliance: the
    update on curves and on the flange (module docstring)."""
    d00, d01, d10, d11 = iterate_tangent(y, psi, yd, pd, v, a1, fy, mz, cs, PL, PR, coef_l,
                                         coef_r, kappa, damp)
    m00 = 1.0 - (d00 * S[0, 0] + d01 * S[1, 0])
    m01 = -(d00 * S[0, 1] + d01 * S[1, 1])
    m10 = -(d10 * S[0, 0] + d11 * S[1, 0])
    m11 = 1.0 - (d10 * S[0, 1] + d11 * S[1, 1])
    det = m00 * m11 - m01 * m10
    return m11 / det, -m01 / det, -m10 / det, m00 / det


@njit(cache=True, inline="always")
def creep_forces(cs, cp, cst, cw, kin):
    """Guidance forces of every wheelset for the car DOF ``u1`` and the interface motion
    ``w1``, ``gq`` of ``kin`` (``limenv.sim.contacts.roles``; module docstring): the new
    ``cst.g`` and the lateral rail forces on the wheels ``cw.Q`` (n_cars, 2 n_ws: left,
    right); returns the largest change of ``cst.g`` relative to the wheel's static load (the
    yaw moment over ``b``). ``cs``, ``cp``, ``cst``, ``cw``: the creep contact's tuples
    (``limenv.sim.contacts.creep``), the Hertz forces ``cw.P`` of the current iterate."""
    u1, u, ud, w1, gq, wc, onb, rslope, v, a1, ws_iface, kappa = kin
    # every array this stage writes is taken out of its tuple first: a write through an
    # attribute of a tuple that the step built (``row_view``) does not reach the array
    cr_cols, cr_vals, cr_f, cr_c, cr_Q, b = cp.cols, cp.vals, cst.g, cw.c, cw.Q, cs.b
    cr_y, cr_psi, cr_J, cr_fresh = cw.y, cw.psi, cw.J, cw.fresh
    change = 0.0
    for c in range(cr_f.shape[0]):
        for w in range(cr_f.shape[1] // 2):
            iy = ws_iface[w, 0]
            ky = 2 * w
            kp = ky + 1
            y_u = _row_dot(cr_cols, cr_vals, ky, u1[c])
            p_u = _row_dot(cr_cols, cr_vals, kp, u1[c])
            yd = (a1 * (y_u - _row_dot(cr_cols, cr_vals, ky, u[c]))
                  - _row_dot(cr_cols, cr_vals, ky, ud[c]))
            pd = (a1 * (p_u - _row_dot(cr_cols, cr_vals, kp, u[c]))
                  - _row_dot(cr_cols, cr_vals, kp, ud[c]))
            wd = wc[c, iy, 1]
            slope = rslope[c, iy]
            if onb[c, iy]:
                wd += a1 * gq[c, iy, 0] + v * gq[c, iy, 1]
                slope += gq[c, iy, 1]
            y = y_u - w1[c, iy]
            yd -= wd
            PL = cw.P[c, 2 * w]
            PR = cw.P[c, 2 * w + 1]
            _scaled(cp.coef[w, 0], PL, cp.P0[w, 0], cr_c[0])
            _scaled(cp.coef[w, 1], PR, cp.P0[w, 1], cr_c[1])
            cr_y[c, w] = y
            cr_psi[c, w] = p_u - slope
            fy, mz, ql, qr = wheelset_guidance_curved(
                y, p_u - slope, yd, pd, v, cs.r0, b, PL, PR, cr_c[0], cr_c[1], cs.mu, cs.clear,
                cs.kf, cs.y0, cs.dy, cs.table, kappa[c, w])
            gy = cr_f[c, ky] - (fy + cp.damp[w, 0] * yd)
            gp = cr_f[c, kp] - (mz + cp.damp[w, 1] * pd)
            if kappa[c, w] != 0.0 or abs(y) > cs.clear:  # on a curve or the flange
                if not cr_fresh[c, w]:  # the step's first such pass: the tangent here
                    j00, j01, j10, j11 = iterate_update(
                        y, p_u - slope, yd, pd, v, a1, fy, mz, cs, PL, PR, cr_c[0], cr_c[1],
                        kappa[c, w], cp.damp[w], cp.g_S[w])
                    cr_J[c, w, 0], cr_J[c, w, 1], cr_J[c, w, 2], cr_J[c, w, 3] = j00, j01, j10, j11
                    cr_fresh[c, w] = 1
                j00, j01, j10, j11 = cr_J[c, w, 0], cr_J[c, w, 1], cr_J[c, w, 2], cr_J[c, w, 3]
            else:
                j00, j01, j10, j11 = cp.J[w, 0, 0], cp.J[w, 0, 1], cp.J[w, 1, 0], cp.J[w, 1, 1]
            dy_ = -(j00 * gy + j01 * gp)
            dp_ = -(j10 * gy + j11 * gp)
            p0 = 0.5 * (cp.P0[w, 0] + cp.P0[w, 1])
            change = max(change, max(abs(dy_), abs(dp_) / b) / p0)
            cr_f[c, ky] += dy_
            cr_f[c, kp] += dp_
            cr_Q[c, ky] = ql
            cr_Q[c, kp] = qr
    return change


@njit(cache=True, inline="always")
def creep_wheel_outputs(cr_Q, ct_P, row, lay):
    """On creep contacts each wheel has a lateral force of its own: the force of the wheel
    on its rail, ``-Q`` of the rail's force ``cr_Q`` (n_cars, 2 n_ws) on it, and the per-wheel
    Q/P, ``max(|Q_L| / P_L, |Q_R| / P_R)`` per wheelset (infinite for a wheel off its rail),
    replace the flange-side assignment of ``wheel_outputs`` in their columns of ``lay``."""
    n_cars = cr_Q.shape[0]
    nws = cr_Q.shape[1] // 2
    for c in range(n_cars):
        for w in range(nws):
            worst = 0.0
            for s in range(2):
                k = 2 * w + s
                P = ct_P[c, k]
                r = abs(cr_Q[c, k]) / P if P > 0.0 else np.inf
                worst = max(worst, r)
                row[lay.wheel_lateral_force + 2 * (c * nws + w) + s] = -cr_Q[c, k]
            row[lay.qp_wheel + c * nws + w] = worst


@njit(cache=True, inline="always")
def guided_wheelset_outputs(y, psi, row, lay):
    """The guided wheelsets' lateral displacement and yaw relative to the track (``y``,
    ``psi``: n_cars, n_ws, as the accepted iterate of ``creep_forces`` left them), written
    car-major."""
    n_cars = y.shape[0]
    nws = y.shape[1]
    for c in range(n_cars):
        for w in range(nws):
            row[lay.wheelset_y + c * nws + w] = y[c, w]
            row[lay.wheelset_yaw + c * nws + w] = psi[c, w]
