"""The per-step outputs: deck response, car-body accelerations, actuators, and the forces
and safety indices of the wheels (paper Eqs. 8, 17; Sec. 3.3.3)."""

from __future__ import annotations

import numpy as np
from numba import njit

from limenv.sim.stages._linalg import _dot3, _dot4, _u
from limenv.sim.stages.track import _irr_weights


@njit(cache=True, inline="always")
def deck_outputs(q, qdd, f_static, G, onb, comp_start, iface_comp, midspan, omega2, qs, row,
                 col_disp, col_acc, col_static):
    """Lateral and vertical girder displacement and acceleration at each midspan (paper Eq.
    10 with the ``midspan`` shapes), and the quasi-static displacement there under the
    static car loads at their current positions: ``qs = sum G^T f_static`` divided by
    ``omega_n^2``. Written span-major (lateral, vertical) from the given columns."""
    n = q.shape[0]
    n_cars = onb.shape[0]
    ni = onb.shape[1]
    for j in range(n):
        qs[j] = 0.0
    for c in range(n_cars):
        for k in range(ni):
            if onb[c, k]:
                f = f_static[k]
                for j in range(_u(comp_start[iface_comp[k]]), _u(n)):
                    qs[j] += G[c, k, 0, j] * f
    for s in range(midspan.shape[0]):
        for d in range(2):
            row[col_disp + 2 * s + d] = _dot3(midspan, s, d, q, 0, n)
            row[col_acc + 2 * s + d] = _dot3(midspan, s, d, qdd, 0, n)
            acc_s = 0.0
            for j in range(n):
                acc_s += midspan[s, d, j] * qs[j] / omega2[j]
            row[col_static + 2 * s + d] = acc_s


@njit(cache=True, inline="always")
def car_outputs(u, udd, f_act, obs_rows, B_act, row, col_obs, col_stroke, col_force):
    """Car-body point accelerations ``obs_rows u''``, actuator strokes ``B_act^T u`` and
    actuator forces of each car, written car-major from the given columns."""
    n_cars = u.shape[0]
    nf = u.shape[1]
    n_obs = obs_rows.shape[0]
    na = B_act.shape[1]
    for c in range(n_cars):
        for o in range(n_obs):
            acc = 0.0
            for i in range(nf):
                acc += obs_rows[o, i] * udd[c, i]
            row[col_obs + c * n_obs + o] = acc
        for a in range(na):
            acc = 0.0
            for i in range(nf):
                acc += B_act[i, a] * u[c, i]
            row[col_stroke + c * na + a] = acc
            row[col_force + c * na + a] = f_act[c, a]


@njit(cache=True, inline="always")
def interface_forces(q1, fc, G, onb, comp_start, iface_comp, T0, T1, T2, t_count, t_cols,
                     t2_count, t2_cols, gq, fk):
    """Force of each car on its interface coordinates for the accepted solution ``q1``:
    ``fk = fc - (T0 G q + T1 G' q + T2 G'' q)`` over the coordinates on the bridge (the
    wheelsets' forces of paper Eq. 8, the plates' reactions); completes ``gq`` with
    ``G'' q``. ``t_count``, ``t_cols`` (``t2_*``) list the coordinates coupled through
    T0|T1 (T2)."""
    n_cars = onb.shape[0]
    ni = onb.shape[1]
    n = q1.shape[0]
    for c in range(n_cars):
        for k in range(ni):
            if onb[c, k]:
                gq[c, k, 2] = _dot4(G, c, k, 2, q1, comp_start[iface_comp[k]], n)
    for c in range(n_cars):
        for k in range(ni):
            acc = fc[c, k]
            for p in range(t_count[k]):
                l = t_cols[k, p]
                if onb[c, l]:
                    acc -= T0[k, l] * gq[c, l, 0] + T1[k, l] * gq[c, l, 1]
            for p in range(t2_count[k]):
                l = t2_cols[k, p]
                if onb[c, l]:
                    acc -= T2[k, l] * gq[c, l, 2]
            fk[c, k] = acc


@njit(cache=True, inline="always")
def wheel_outputs(fk, ws_iface, half_spacing, P_static, row, lay):
    """Wheel loads and safety indices of every wheelset from its interface forces ``fk``
    (paper Eq. 8; Sec. 3.3.3), written car-major into ``row`` at the columns of ``lay``.

    The wheelset's vertical force ``P = -f_z`` and roll moment ``f_r`` split into
    ``P_L, P_R = (P -+ f_r / B) / 2`` (B the contact half spacing); the lateral force
    ``H = f_y``; the derailment factor Q/P with all of H on the flange-side wheel and with H
    in proportion to the loads; the offload factor ``dP/P = (P_static - P) / P_static`` per
    wheel; each wheel's lateral force (the wheelsets follow the track here, so all of H on
    the flange-side wheel) and the per-wheel Q/P. A negative index in ``ws_iface`` marks a
    coordinate the vehicle does not have.
    """
    n_cars = fk.shape[0]
    nws = ws_iface.shape[0]
    for c in range(n_cars):
        for w in range(nws):
            fy = fk[c, ws_iface[w, 0]] if ws_iface[w, 0] >= 0 else 0.0
            fr = fk[c, ws_iface[w, 1]] if ws_iface[w, 1] >= 0 else 0.0
            fz = fk[c, ws_iface[w, 2]]
            P = -fz
            PL = 0.5 * (P - fr / half_spacing)
            PR = 0.5 * (P + fr / half_spacing)
            _wheel_indices(c * nws + w, PL, PR, P, fy, P_static[w, 0], P_static[w, 1], row, lay)


@njit(cache=True, inline="always")
def _wheel_qp(Q, P):
    """One wheel's derailment factor |Q| / P (infinite for a wheel off its rail)."""
    return abs(Q) / P if P > 0.0 else np.inf


@njit(cache=True, inline="always")
def _wheel_indices(j, PL, PR, P, fy, PL0, PR0, row, lay):
    """Wheel loads, lateral force, Q/P (both splits), dP/P, and the per-wheel lateral force
    and Q/P with all of H on the flange-side wheel, of wheelset ``j`` of the train into
    ``row``."""
    row[lay.wheel_load + 2 * j] = PL
    row[lay.wheel_load + 2 * j + 1] = PR
    row[lay.lateral_force + j] = fy
    # all of H on the flange-side wheel: H > 0 pushes the track to the left
    pf = PL if fy >= 0.0 else PR
    row[lay.qp_flange + j] = abs(fy) / pf if pf > 0.0 else np.inf
    row[lay.qp_prop + j] = abs(fy) / P if P > 0.0 else np.inf
    row[lay.dpp + 2 * j] = (PL0 - PL) / PL0
    row[lay.dpp + 2 * j + 1] = (PR0 - PR) / PR0
    QL = fy if fy >= 0.0 else 0.0
    QR = fy if fy < 0.0 else 0.0
    row[lay.wheel_lateral_force + 2 * j] = QL
    row[lay.wheel_lateral_force + 2 * j + 1] = QR
    row[lay.qp_wheel + j] = max(_wheel_qp(QL, PL), _wheel_qp(QR, PR))


@njit(cache=True, inline="always")
def contact_wheel_outputs(fk, ct_P, ws_iface, P_static, row, lay):
    """``wheel_outputs`` on elastic contacts: the wheel loads are the Hertz forces ``ct_P``
    (n_cars, n_ws*2) themselves, the lateral force H the wheelset's interface force; a wheel
    off its rail reports P = 0 (dP/P = 1) and 1 in its loss-of-contact column. Returns the
    number of wheels off their rails."""
    n_cars = fk.shape[0]
    nws = ws_iface.shape[0]
    lost = 0
    for c in range(n_cars):
        for w in range(nws):
            fy = fk[c, ws_iface[w, 0]] if ws_iface[w, 0] >= 0 else 0.0
            PL = ct_P[c, 2 * w]
            PR = ct_P[c, 2 * w + 1]
            j = c * nws + w
            _wheel_indices(j, PL, PR, PL + PR, fy, P_static[w, 0], P_static[w, 1], row, lay)
            for s in range(2):
                off = PL <= 0.0 if s == 0 else PR <= 0.0
                row[lay.contact_loss + 2 * j + s] = 1.0 if off else 0.0
                lost += 1 if off else 0
    return lost


@njit(cache=True, inline="always")
def free_wheelset_outputs(u, dofs, row, lay):
    """The free wheelsets' vertical displacement and roll and the rail masses' vertical
    displacement under each wheel, from the car DOF ``u`` at the indices ``dofs`` (n_ws, 4:
    wheelset z, roll, rail left z, rail right z), written car-major."""
    n_cars = u.shape[0]
    nws = dofs.shape[0]
    for c in range(n_cars):
        for w in range(nws):
            j = c * nws + w
            row[lay.wheelset_z + j] = u[c, dofs[w, 0]]
            row[lay.wheelset_roll + j] = u[c, dofs[w, 1]]
            row[lay.rail_z + 2 * j] = u[c, dofs[w, 2]]
            row[lay.rail_z + 2 * j + 1] = u[c, dofs[w, 3]]


@njit(cache=True, inline="always")
def track_plane_wheel_outputs(xf, car_off, iface_off, ws_iface, iface_irr, w1, irr, irr_x0,
                              irr_dx, row, lay):
    """The wheels' lateral forces in the plane of the rails (``Scenario.tilt_gravity``).

    The contacts write the forces in fixed axes (y horizontal). On a track rolled by theta
    (the deck's roll at the wheelset plus the cross-level of the irregularity, theta =
    (z_L - z_R) / (2 B)), the force of a wheel on its rail across the rail plane is
    ``Q cos theta - P sin theta``, to first order ``Q - theta P`` (P the load, normal to the
    rail plane to the same order). Per wheelset the lateral force becomes ``H - theta
    (P_L + P_R)`` with its flange-side Q/P and Q/P with H in proportion to the loads, and
    each wheel's lateral force ``Q_i - theta P_i`` with the per-wheel Q/P where the wheels
    have forces of their own (guided wheelsets, ``contact="creep"``); elsewhere the wheel
    series keep their meaning, all of the wheelset's force on its flange-side wheel. A car
    at rest on a static cross-level then reports the weight component -W theta, which fixed
    axes show as zero."""
    own = lay.wheelset_yaw > lay.wheelset_y  # guided wheelsets: each wheel its own force
    n_cars = car_off.shape[0]
    nws = ws_iface.shape[0]
    n_irr = irr.shape[0]
    for c in range(n_cars):
        for w in range(nws):
            k = ws_iface[w, 1]
            if k < 0 or ws_iface[w, 0] < 0:
                continue
            theta = w1[c, k]
            if not iface_irr[k]:  # the contact carries the cross-level: add it here
                x = xf + car_off[c] + iface_off[k]
                i, s, h00, h10, h01, h11 = _irr_weights(n_irr, irr_x0, irr_dx, x)
                theta += (h00 * irr[i, 1, 0] + h10 * irr_dx * irr[i, 1, 1]
                          + h01 * irr[i + 1, 1, 0] + h11 * irr_dx * irr[i + 1, 1, 1])
            j = c * nws + w
            PL = row[lay.wheel_load + 2 * j]
            PR = row[lay.wheel_load + 2 * j + 1]
            fy = row[lay.lateral_force + j] - theta * (PL + PR)
            row[lay.lateral_force + j] = fy
            pf = PL if fy >= 0.0 else PR
            row[lay.qp_flange + j] = abs(fy) / pf if pf > 0.0 else np.inf
            row[lay.qp_prop + j] = abs(fy) / (PL + PR) if PL + PR > 0.0 else np.inf
            if own:
                QL = row[lay.wheel_lateral_force + 2 * j] - theta * PL
                QR = row[lay.wheel_lateral_force + 2 * j + 1] - theta * PR
            else:
                QL = fy if fy >= 0.0 else 0.0
                QR = fy if fy < 0.0 else 0.0
            row[lay.wheel_lateral_force + 2 * j] = QL
            row[lay.wheel_lateral_force + 2 * j + 1] = QR
            row[lay.qp_wheel + j] = max(_wheel_qp(QL, PL), _wheel_qp(QR, PR))
