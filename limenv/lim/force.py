"""LIM normal force and its first moments over the motor footprint (paper Eqs. 1-3).

The gap over the footprint is linear, Z(xi, eta) = Z0 + dz + slope_x*xi + slope_y*eta with
xi in [-l/2, l/2] along x and eta in [-w/2, w/2] along y (paper Eq. 2, small angles). With the
attraction density f(Z) > 0 the kernel returns

    F   = integral of f          (attraction magnitude: pulls the bogie down, the plate up) [N]
    M_y = integral of xi * f     [N m]
    M_x = integral of eta * f    [N m]

times the current factor (I/I0)^2, their derivatives with respect to (dz, slope_x, slope_y),
the minimum gap and two flags (gap outside the valid range somewhere on the footprint; minimum
gap at or below the clearance = collision).

'paper' law: the quadratic of Eq. 1, held at the range end outside the valid range (docs/MODEL.md).
Where the footprint lies inside the range the integrals are closed forms of the moments of the
rectangle. Where it straddles a range end, the rectangle is cut along the straight lines
Z = gap_min and Z = gap_max into convex polygons, and each piece (a polynomial of degree <= 3
per integrand) is integrated exactly by a degree-4 triangle rule on a fan of triangles.
The clamped density is continuous, so the derivative of each integral is the integral of the
derivative (the boundary terms cancel).
'inverse_square' law: f = F0/A (g_e0/(g_e0 + Z - Z0))^2 everywhere (no clamp; the flag still
reports gaps outside the valid range), integrated by tensor Gauss-Legendre points.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from limenv import validation as v
from limenv.lim.config import LimConfig

# Dunavant degree-4 rule on the unit triangle: barycentric points and weights summing to 1.
_TRI_A = (0.445948490915965, 0.091576213509771)
_TRI_W = (0.223381589678011, 0.109951743655322)


@njit(cache=True)
def _clip_half_plane(px, py, n, a, b, c, sign, ox, oy):
    """Keep the part of polygon (px, py)[:n] where sign*(a x + b y + c) <= 0; returns its size."""
    m = 0
    for i in range(n):
        j = (i + 1) % n
        si = sign * (a * px[i] + b * py[i] + c)
        sj = sign * (a * px[j] + b * py[j] + c)
        if si <= 0.0:
            ox[m] = px[i]
            oy[m] = py[i]
            m += 1
        if (si < 0.0 < sj) or (sj < 0.0 < si):
            t = si / (si - sj)
            ox[m] = px[i] + t * (px[j] - px[i])
            oy[m] = py[i] + t * (py[j] - py[i])
            m += 1
    return m


@njit(cache=True)
def _accumulate_polygon(px, py, n, gc, sx, sy, c0, c1, c2, g_hold, clamped, acc):
    """Add the integrals over polygon (px, py)[:n] to acc (F, M_y, M_x, then the 3x3 Jacobian).

    clamped: the density is the constant f(g_hold) there (zero derivatives); otherwise the
    quadratic c2 g^2 + c1 g + c0 of the local gap g = gc + sx x + sy y.
    """
    f_hold = c2 * g_hold * g_hold + c1 * g_hold + c0
    for t in range(1, n - 1):
        x0, y0 = px[0], py[0]
        x1, y1 = px[t], py[t]
        x2, y2 = px[t + 1], py[t + 1]
        area = 0.5 * abs((x1 - x0) * (y2 - y0) - (x2 - x0) * (y1 - y0))
        if area == 0.0:
            continue
        for r in range(2):
            a = _TRI_A[r]
            w = _TRI_W[r] * area
            for p in range(3):
                # the three permutations of barycentric (1 - 2a, a, a)
                l0 = 1.0 - 2.0 * a if p == 0 else a
                l1 = 1.0 - 2.0 * a if p == 1 else a
                l2 = 1.0 - 2.0 * a if p == 2 else a
                x = l0 * x0 + l1 * x1 + l2 * x2
                y = l0 * y0 + l1 * y1 + l2 * y2
                if clamped:
                    f = f_hold
                    df = 0.0
                else:
                    g = gc + sx * x + sy * y
                    f = c2 * g * g + c1 * g + c0
                    df = 2.0 * c2 * g + c1
                acc[0] += w * f
                acc[1] += w * x * f
                acc[2] += w * y * f
                acc[3] += w * df
                acc[4] += w * x * df
                acc[5] += w * y * df
                acc[6] += w * x * df
                acc[7] += w * x * x * df
                acc[8] += w * x * y * df
                acc[9] += w * y * df
                acc[10] += w * x * y * df
                acc[11] += w * y * y * df


@njit(cache=True)
def _paper_straddling(gc, sx, sy, hl, hw, c0, c1, c2, g_lo, g_hi, acc):
    """Piecewise-exact integrals when the footprint straddles gap_min and/or gap_max."""
    rx = np.array([-hl, hl, hl, -hl])
    ry = np.array([-hw, -hw, hw, hw])
    ax = np.empty(8)
    ay = np.empty(8)
    bx = np.empty(8)
    by = np.empty(8)
    # below the range: g <= g_lo, density held at f(g_lo)
    n = _clip_half_plane(rx, ry, 4, sx, sy, gc - g_lo, 1.0, ax, ay)
    if n >= 3:
        _accumulate_polygon(ax, ay, n, gc, sx, sy, c0, c1, c2, g_lo, True, acc)
    # inside the range: g_lo <= g <= g_hi
    n = _clip_half_plane(rx, ry, 4, sx, sy, gc - g_lo, -1.0, ax, ay)
    if n >= 3:
        n = _clip_half_plane(ax, ay, n, sx, sy, gc - g_hi, 1.0, bx, by)
        if n >= 3:
            _accumulate_polygon(bx, by, n, gc, sx, sy, c0, c1, c2, 0.0, False, acc)
    # above the range: g >= g_hi, density held at f(g_hi)
    n = _clip_half_plane(rx, ry, 4, sx, sy, gc - g_hi, -1.0, ax, ay)
    if n >= 3:
        _accumulate_polygon(ax, ay, n, gc, sx, sy, c0, c1, c2, g_hi, True, acc)


# positions in ``LimConfig.kernel_params()`` (its docstring gives the layout)
(P_LAW, P_Z0, P_LENGTH, P_WIDTH, P_C0, P_C1, P_C2, P_GAP_MIN, P_GAP_MAX, P_CLEARANCE, P_F0,
 P_GE0, P_N_GAUSS, P_NODES) = range(14)  # nodes from P_NODES, then the weights


@njit(cache=True)
def lim_force(dz, slope_x, slope_y, current_factor, params):
    """Normal force of one motor; see the module docstring.

    Arguments: dz = z_bogie - z_plate [m], slope_x = -pitch_bogie, slope_y = roll_bogie -
    roll_plate [rad], current_factor = (I/I0)^2, params = LimConfig.kernel_params().
    Returns the tuple (F, M_y, M_x, dF_ddz, dF_dsx, dF_dsy, dMy_ddz, dMy_dsx, dMy_dsy,
    dMx_ddz, dMx_dsx, dMx_dsy, min_gap, out_of_range, collision).
    """
    law = params[P_LAW]
    z0 = params[P_Z0]
    hl = 0.5 * params[P_LENGTH]
    hw = 0.5 * params[P_WIDTH]
    c0 = params[P_C0]
    c1 = params[P_C1]
    c2 = params[P_C2]
    g_lo = params[P_GAP_MIN]
    g_hi = params[P_GAP_MAX]
    clearance = params[P_CLEARANCE]
    f0 = params[P_F0]
    ge0 = params[P_GE0]
    n_gauss = int(params[P_N_GAUSS])
    area = 4.0 * hl * hw

    gc = z0 + dz  # gap at the motor centre (paper Eq. 2)
    spread = abs(slope_x) * hl + abs(slope_y) * hw
    g_min = gc - spread
    g_max = gc + spread
    out_of_range = g_min < g_lo or g_max > g_hi
    collision = g_min <= clearance

    s = current_factor
    if law == 0.0 and g_min >= g_lo and g_max <= g_hi:
        # closed form: moments of the rectangle, int xi^2 = A l^2/12, int eta^2 = A w^2/12
        # (the common case; returned without touching an array)
        ixx = area * hl * hl / 3.0
        iyy = area * hw * hw / 3.0
        f = c2 * gc * gc + c1 * gc + c0
        df = 2.0 * c2 * gc + c1
        dF_dsx = 2.0 * c2 * slope_x * ixx
        dF_dsy = 2.0 * c2 * slope_y * iyy
        return (s * (area * f + c2 * (slope_x * slope_x * ixx + slope_y * slope_y * iyy)),
                s * slope_x * ixx * df, s * slope_y * iyy * df,
                s * area * df, s * dF_dsx, s * dF_dsy,
                s * dF_dsx, s * ixx * df, 0.0,
                s * dF_dsy, 0.0, s * iyy * df,
                g_min, out_of_range, collision)

    acc = np.zeros(12)
    if law == 0.0:
        if g_max <= g_lo or g_min >= g_hi:
            g_hold = g_lo if g_max <= g_lo else g_hi
            acc[0] = area * (c2 * g_hold * g_hold + c1 * g_hold + c0)
        else:
            _paper_straddling(gc, slope_x, slope_y, hl, hw, c0, c1, c2, g_lo, g_hi, acc)
    else:
        # inverse square in the effective gap (docs/MODEL.md option)
        dens = f0 / area
        for i in range(n_gauss):
            x = hl * params[P_NODES + i]
            wx = hl * params[P_NODES + n_gauss + i]
            for j in range(n_gauss):
                y = hw * params[P_NODES + j]
                w = wx * hw * params[P_NODES + n_gauss + j]
                u = ge0 + gc + slope_x * x + slope_y * y - z0
                f = dens * (ge0 / u) ** 2
                df = -2.0 * f / u
                acc[0] += w * f
                acc[1] += w * x * f
                acc[2] += w * y * f
                acc[3] += w * df
                acc[4] += w * x * df
                acc[5] += w * y * df
                acc[7] += w * x * x * df
                acc[8] += w * x * y * df
                acc[11] += w * y * y * df
        acc[6] = acc[4]
        acc[9] = acc[5]
        acc[10] = acc[8]
    return (s * acc[0], s * acc[1], s * acc[2], s * acc[3], s * acc[4], s * acc[5],
            s * acc[6], s * acc[7], s * acc[8], s * acc[9], s * acc[10], s * acc[11],
            g_min, out_of_range, collision)


@njit(cache=True)
def gap_variables(z_bogie, roll_bogie, pitch_bogie, z_plate, roll_plate):
    """(dz, slope_x, slope_y) of lim_force from bogie and plate motion (our axes: a point at
    x moves by -x*pitch, at y by +y*roll)."""
    return z_bogie - z_plate, -pitch_bogie, roll_bogie - roll_plate


@njit(cache=True)
def lim_generalized_forces(force, moment_y, moment_x):
    """Generalized forces of the attraction: on the bogie (z, roll, pitch) and on the plate
    (z, roll), i.e. exerted by the car on the track. Each pair is equal and opposite."""
    return -force, -moment_x, moment_y, force, moment_x


class LimForce(NamedTuple):
    """Result of :func:`lim_force_checked`; jacobian rows (F, M_y, M_x), columns (dz, sx, sy)."""

    force: float  # attraction [N]
    moment_y: float  # integral of xi * f [N m]
    moment_x: float  # integral of eta * f [N m]
    jacobian: np.ndarray  # (3, 3) d(F, M_y, M_x) / d(dz [m], slope_x [rad], slope_y [rad])
    min_gap: float  # smallest gap over the footprint [m]
    out_of_range: bool
    collision: bool


def current_factor(current_ratio: float) -> float:
    """Force factor (I/I0)^2 for a primary current ratio I/I0 (docs/MODEL.md, fixed slip)."""
    return v.non_negative("current_ratio", current_ratio) ** 2


def lim_force_checked(dz: float, slope_x: float, slope_y: float, current_factor: float = 1.0,
                      cfg: LimConfig | None = None) -> LimForce:
    """Validated Python call of :func:`lim_force` (dz [m], slopes [rad], factor (I/I0)^2)."""
    cfg = LimConfig() if cfg is None else cfg
    dz = v.in_range("dz", dz, -cfg.design_gap, 1.0)
    slope_x = v.in_range("slope_x", slope_x, -0.1, 0.1)
    slope_y = v.in_range("slope_y", slope_y, -0.1, 0.1)
    factor = v.non_negative("current_factor", current_factor)
    out = lim_force(dz, slope_x, slope_y, factor, cfg.kernel_params())
    return LimForce(out[0], out[1], out[2], np.array(out[3:12]).reshape(3, 3), out[12],
                    bool(out[13]), bool(out[14]))


def linear_stiffness(cfg: LimConfig | None = None) -> np.ndarray:
    """Jacobian d(F, M_y, M_x)/d(dz, slope_x, slope_y) at the level design gap, rated current.

    Negative definite (the attraction grows as the gap closes): the tangent stiffness of the
    motor between bogie and plate for a modal analysis 'with LIM'.
    """
    return lim_force_checked(0.0, 0.0, 0.0, 1.0, cfg).jacobian
