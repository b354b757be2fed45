"""LIM forces between each motor (on its bogie) and the reaction plate (on the track)."""

from __future__ import annotations

import numpy as np
from numba import njit

from limenv.lim import lim_force


@njit(cache=True, inline="always")
def lim_forces(u1, w1, gq, rslope, currents, motor_dofs, motor_iface, lim_params, lim_f0,
               lim_z0, lim_half_len, lim_half_wid, min_clearance, lim_u, lim_w, row, col_gap,
               col_gap_min, col_force):
    """LIM forces of every motor for the car DOF ``u1`` and interface displacements ``w1``
    (paper Eqs. 1-3, 9); returns the largest change against the stored forces and whether
    a motor struck the plate.

    The gap over the footprint (Eq. 2): centre ``dz`` = bogie vertical minus plate vertical
    (beyond the design gap ``lim_z0``), slope along x from the bogie pitch (nose-down closes
    the gap ahead) and the plate's slope (deck ``G' q`` plus the track ``rslope``), slope
    across from bogie roll minus plate roll. ``lim_force`` integrates Eq. 1 over it (Eq. 3)
    times ``(I/I0)^2`` of ``currents`` (n_cars*nm). The forces replace ``lim_u`` (on the
    bogie, Eq. 9: dF_z beyond the static force, roll -M_x, pitch +M_y) and ``lim_w`` (on
    the plate: F_z, M_x); the change is measured in force units (moments over the motor's
    half width and half length). The centre gap, footprint minimum gap and force go into
    ``row`` at the columns ``col_gap``, ``col_gap_min``, ``col_force`` (+ c*nm + k).
    """
    n_cars = lim_u.shape[0]
    nm = lim_u.shape[1]
    change = 0.0
    collide = False
    for c in range(n_cars):
        for k in range(nm):
            pz = motor_iface[k, 0]
            dz = u1[c, motor_dofs[k, 0]] - w1[c, pz]  # paper Eq. 2
            plate_slope = gq[c, pz, 1] + rslope[c, pz]
            slope_x = -u1[c, motor_dofs[k, 2]] - plate_slope
            slope_y = u1[c, motor_dofs[k, 1]] - w1[c, motor_iface[k, 1]]
            cf = currents[c * nm + k]
            res = lim_force(dz, slope_x, slope_y, cf * cf, lim_params)
            F = res[0]
            My = res[1]
            Mx = res[2]
            gmin = (lim_z0 + dz - abs(slope_x) * lim_half_len
                    - abs(slope_y) * lim_half_wid)
            if gmin <= min_clearance:
                collide = True
            nu0 = -(F - lim_f0)
            nu1 = -Mx
            nu2 = My
            dch = abs(nu0 - lim_u[c, k, 0])
            dch = max(dch, abs(nu1 - lim_u[c, k, 1]) / lim_half_wid)
            dch = max(dch, abs(nu2 - lim_u[c, k, 2]) / lim_half_len)
            change = max(change, dch)
            lim_u[c, k, 0] = nu0
            lim_u[c, k, 1] = nu1
            lim_u[c, k, 2] = nu2
            lim_w[c, k, 0] = F
            lim_w[c, k, 1] = Mx
            jm = c * nm + k
            row[col_gap + jm] = lim_z0 + dz
            row[col_gap_min + jm] = gmin
            row[col_force + jm] = F
    return change, collide


@njit(cache=True, inline="always")
def _plate_at(plate, x0, dx, x, col):
    """Column ``col`` of the plate table (``limenv.sim.assembly.plate_table``) at ``x``,
    linear between its grid points."""
    n = plate.shape[0]
    p = (x - x0) / dx
    i = int(np.floor(p))
    if i < 0:
        return plate[0, col]
    if i > n - 2:
        return plate[n - 1, col]
    s = p - i
    return (1.0 - s) * plate[i, col] + s * plate[i + 1, col]


@njit(cache=True, inline="always")
def plate_clearance(xf, car_off, iface_off, u1, w1, gq, rslope, motor_dofs, motor_iface, plate,
                    plate_x0, plate_dx, plate_xi, lim_z0, lim_half_wid, min_clearance, row,
                    col_gap_min):
    """The smallest mechanical gap of every motor over the track's shape under its footprint;
    returns whether a motor struck the plate.

    The force law sees the plate as the least-squares plane of the track under the
    footprint (``lim_forces``: centre ``w1``, slope ``gq' + rslope``, roll ``w1``). The
    plate's own profile deviates from that plane by ``res(xi) = r_p(x + xi) - (zbar +
    sbar xi)`` (the plate table's columns 3, 0, 1); the gap at station ``xi`` of
    ``plate_xi`` across the motor's half width is

        g(xi) = z0 + dz + slope_x xi - res(xi) - |phi_bogie - phi_deck - theta_p(x + xi)| w/2

    (``theta_p`` the plate's roll there, column 4, and ``phi_deck`` the deck's roll: ``w1``
    less the footprint's mean roll, column 2). The smallest over the stations replaces the
    tangent-plane value of ``lim_forces`` at ``col_gap_min`` (+ c*nm + k)."""
    n_cars = u1.shape[0]
    nm = motor_dofs.shape[0]
    collide = False
    for c in range(n_cars):
        for k in range(nm):
            pz = motor_iface[k, 0]
            pr = motor_iface[k, 1]
            x = xf + car_off[c] + iface_off[pz]
            zbar = _plate_at(plate, plate_x0, plate_dx, x, 0)
            sbar = _plate_at(plate, plate_x0, plate_dx, x, 1)
            tbar = _plate_at(plate, plate_x0, plate_dx, x, 2)
            dz = u1[c, motor_dofs[k, 0]] - w1[c, pz]
            slope_x = -u1[c, motor_dofs[k, 2]] - (gq[c, pz, 1] + rslope[c, pz])
            roll = u1[c, motor_dofs[k, 1]] - (w1[c, pr] - tbar)
            gmin = np.inf
            for j in range(plate_xi.shape[0]):
                xi = plate_xi[j]
                res = _plate_at(plate, plate_x0, plate_dx, x + xi, 3) - zbar - sbar * xi
                theta = _plate_at(plate, plate_x0, plate_dx, x + xi, 4)
                g = lim_z0 + dz + slope_x * xi - res - abs(roll - theta) * lim_half_wid
                gmin = min(gmin, g)
            if gmin <= min_clearance:
                collide = True
            row[col_gap_min + c * nm + k] = gmin
    return collide
