"""Track kinematics: where each interface coordinate is and what the track imposes there.

An interface coordinate ``k`` of car ``c`` (a wheelset's lateral, roll, vertical motion, a
reaction plate's vertical and roll motion) sits at ``x = x_front + car_off[c] + iface_off[k]``.
On the bridge its motion is the deck's, through the track-line mode shapes (paper Eq. 10),
plus the rail irregularity (Eq. 12): ``w = G(x) q + r(x)``; off the bridge ``G = 0``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from limenv.sim.stages._linalg import _dot4, _u
from limenv.sim.stages.lim import _plate_at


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


@njit(cache=True, inline="always")
def track_input(xf, v, car_off, iface_off, iface_comp, iface_irr, comp_start, shape, elem_len,
                bridge_len, irr, irr_x0, irr_dx, plate, hv, ha, G, onb, rslope, wc):
    """Interface kinematics of the whole train with its front axle at ``xf`` (paper Eqs.
    10, 12); returns the number of coordinates on the bridge.

    Writes, per car ``c`` and coordinate ``k``: ``onb`` (1 on the bridge), the mode shapes
    ``G[c, k, d]`` and their x-derivatives ``d = 0, 1, 2`` (on the bridge only), the slope
    of the irregularity ``rslope`` = dr/dx, and the parts of ``w``, ``w'``, ``w''`` at the new
    time that do not depend on ``q_{n+1}`` (``wc``): the irregularity ``r, v r_x, v^2 r_xx``
    plus the Newmark history of the deck, ``G hv`` and ``G ha + 2 v G' hv`` (from
    ``w' = G q' + v G' q + r'`` and ``w'' = G q'' + 2 v G' q' + v^2 G'' q + r''``; the
    parts through ``q_{n+1}`` enter the modal assembly through ``T0``, ``T1``, ``T2``).

    ``iface_irr[k]``: 0 no irregularity, 1 the wheelset table ``irr``, 2 the reaction
    plate's table ``plate`` (``limenv.sim.assembly.plate_table``, on the grid of ``irr``):
    a plate's vertical coordinate takes the least-squares plane of the track under the
    footprint (centre ``zbar``, slope ``sbar`` into ``rslope``), its roll the footprint's
    mean roll; the plate has no mass and no damping, so its rates enter no force and are
    left at the deck's.
    """
    n_cars = onb.shape[0]
    ni = onb.shape[1]
    n = hv.shape[0]
    n_elem = shape.shape[0]
    n_irr = irr.shape[0]
    n_on = 0
    for c in range(n_cars):
        xc = xf + car_off[c]
        x_w = np.nan  # position of the irregularity weights (shared by a wheelset's DOF)
        iw = 0
        sw = 0.0
        h00 = 0.0
        h10 = 0.0
        h01 = 0.0
        h11 = 0.0
        for k in range(ni):
            xk = xc + iface_off[k]
            comp = iface_comp[k]
            j0 = comp_start[comp]
            if 0.0 <= xk <= bridge_len:
                onb[c, k] = 1
                n_on += 1
                _shape_into(shape, elem_len, n_elem, xk, comp, j0, G, c, k)
            else:
                onb[c, k] = 0
            if iface_irr[k] == 2:
                if comp == 2:
                    r0 = _plate_at(plate, irr_x0, irr_dx, xk, 0)
                    rslope[c, k] = _plate_at(plate, irr_x0, irr_dx, xk, 1)
                else:
                    r0 = _plate_at(plate, irr_x0, irr_dx, xk, 2)
                    rslope[c, k] = 0.0
                r1 = 0.0  # the plate's rates enter no force
                r2 = 0.0
            elif iface_irr[k]:
                if xk != x_w:
                    x_w = xk
                    iw, sw, h00, h10, h01, h11 = _irr_weights(n_irr, irr_x0, irr_dx, xk)
                r0, r1, r2 = _irr_eval(irr, irr_dx, iw, sw, h00, h10, h01, h11, comp, v)
            else:
                r0 = 0.0
                r1 = 0.0
                r2 = 0.0
            if iface_irr[k] != 2:
                rslope[c, k] = r1 / v
            if onb[c, k]:
                r1 += _dot4(G, c, k, 0, hv, j0, n)
                r2 += _dot4(G, c, k, 0, ha, j0, n) + 2.0 * v * _dot4(G, c, k, 1, hv, j0, n)
            wc[c, k, 0] = r0
            wc[c, k, 1] = r1
            wc[c, k, 2] = r2
    return n_on
