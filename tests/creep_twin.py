"""Independent numpy twin of the wheelset's guidance law (``limenv.vehicle.guidance``).

Written from the model's definitions (docs/CONTACT.md; the docstrings of
``limenv.vehicle.guidance``, ``limenv.vehicle.creep`` and ``limenv.vehicle.wheel_profile``),
vectorised over any number of wheelset states, so that the dense twin of the coupled step
checks the creep law instead of reusing the compiled one.

Definitions, wheel by wheel (L left, R right, y to the left, V the speed):

- contact functions ``r_L - r_R``, ``delta_L``, ``delta_R`` (and the roll) tabulated at
  ``y0 + i dy``; read by linear interpolation between the samples, the end samples held
  beyond the table;
- creepages: ``nu_x = -/+ (b psi'/V + (r_L - r_R) / (2 r0))`` (L: minus, R: plus; the
  wheelset rolls freely, so the common part vanishes), ``nu_y = y'/V - psi`` on both
  wheels, spin ``phi = psi'/V -/+ sin(delta) / r0`` (L: minus, R: plus);
- Kalker's linear law on the wheel: ``F_x = -f11 nu_x``, ``F_y = -f22 nu_y - f23 phi``,
  ``M_z = f23 nu_y - f33 phi``;
- Shen-Hedrick-Elkins: the resultant ``|F| = hypot(F_x, F_y)`` against the friction limit
  ``mu N``, ``N = P / cos(delta)`` the normal force of the vertical load ``P``; with
  ``beta = |F| / (mu N)`` the saturated resultant is ``mu N (beta - beta^2/3 + beta^3/27)``
  up to ``beta = 3`` and ``mu N`` beyond; ``F_x, F_y, M_z`` all shrink by the ratio
  saturated / linear (no force at all on a wheel without normal force);
- normal force, lateral part: ``-P tan(delta_L)`` on the left wheel, ``+P tan(delta_R)`` on
  the right;
- flange: beyond the clearance ``c`` the flange on the side the wheelset moved to presses
  on its rail, a one-sided spring ``-k (|y| - c) sign(y)`` on that wheel (left for y > 0);
- on the wheelset: ``F_y = Q_L + Q_R`` and ``M_z = b (F_x,R - F_x,L) + M_z,L + M_z,R``.
"""

from __future__ import annotations

import numpy as np


def naive_contact_functions(y, y0, dy, table):
    """(r_L - r_R, delta_L, delta_R, roll), each shaped like ``y``: ``table`` (n, 4) sampled
    at ``y0 + i dy``, linear between samples, the end samples held outside."""
    table = np.asarray(table, dtype=float)
    index = (np.asarray(y, dtype=float) - y0) / dy  # position on the grid in samples
    knots = np.arange(table.shape[0], dtype=float)
    return tuple(np.interp(index, knots, table[:, j]) for j in range(table.shape[1]))


def shen_hedrick_elkins(magnitude, limit):
    """Ratio of the saturated to the linear creep force for the linear resultant
    ``magnitude`` and the friction limit ``limit = mu N`` (1 at zero creep force, 0 without
    normal force)."""
    magnitude = np.asarray(magnitude, dtype=float)
    limit = np.asarray(limit, dtype=float)
    has_load = limit > 0.0
    safe_limit = np.where(has_load, limit, 1.0)
    beta = magnitude / safe_limit
    saturated = safe_limit * np.where(beta < 3.0, beta - beta ** 2 / 3.0 + beta ** 3 / 27.0,
                                      1.0)
    moving = magnitude > 0.0
    ratio = np.where(moving, saturated / np.where(moving, magnitude, 1.0), 1.0)
    return np.where(has_load, ratio, 0.0)


def wheel_creep(nu_x, nu_y, spin, coef, load, angle, friction):
    """(F_x, F_y, M_z, beta) of a wheel: Kalker's linear forces from the creepages and
    ``coef`` (..., 4) = (f11, f22, f23, f33), saturated at ``friction P / cos(angle)``."""
    coef = np.asarray(coef, dtype=float)
    f11, f22, f23, f33 = (coef[..., j] for j in range(4))
    fx = -f11 * nu_x
    fy = -(f22 * nu_y + f23 * spin)
    mz = f23 * nu_y - f33 * spin
    limit = friction * np.asarray(load, dtype=float) / np.cos(angle)
    linear = np.hypot(fx, fy)
    ratio = shen_hedrick_elkins(linear, limit)
    beta = np.where(limit > 0.0, linear / np.where(limit > 0.0, limit, 1.0), np.inf)
    return ratio * fx, ratio * fy, ratio * mz, beta


def naive_flange(y, clearance, stiffness):
    """The flange's lateral force on the wheelset: ``-k (|y| - c) sign(y)`` beyond ``c``."""
    y = np.asarray(y, dtype=float)
    return -stiffness * np.sign(y) * np.maximum(np.abs(y) - clearance, 0.0)


def naive_wheelset_guidance_parts(y, psi, y_rate, psi_rate, speed, r0, b, load_l, load_r,
                                  coef_l, coef_r, friction, clearance, flange_k, y0, dy,
                                  table):
    """``naive_wheelset_guidance`` with the wheels' ``beta`` (linear creep resultant over
    the friction limit) appended: (F_y, M_z, Q_L, Q_R, beta_L, beta_R)."""
    y, psi, y_rate, psi_rate, speed = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (y, psi, y_rate, psi_rate, speed)))
    dr, delta_l, delta_r, _ = naive_contact_functions(y, y0, dy, table)
    yaw = b * psi_rate / speed + dr / (2.0 * r0)
    lateral = y_rate / speed - psi
    side = np.array([1.0, -1.0]).reshape((2,) + (1,) * y.ndim)  # left, right
    delta = np.stack([delta_l, delta_r])
    nu_x = -side * yaw
    spin = psi_rate / speed - side * np.sin(delta) / r0
    coef = np.stack([np.broadcast_to(np.asarray(c, dtype=float), y.shape + (4,))
                     for c in (coef_l, coef_r)])
    load = np.stack([np.broadcast_to(np.asarray(p, dtype=float), y.shape)
                     for p in (load_l, load_r)])
    fx, fy, mz, beta = wheel_creep(nu_x, lateral, spin, coef, load, delta, friction)
    flange = naive_flange(y, clearance, flange_k)
    q = fy - side * load * np.tan(delta)
    q = q + np.stack([np.where(y > 0.0, flange, 0.0), np.where(y < 0.0, flange, 0.0)])
    moment = b * (fx[1] - fx[0]) + mz.sum(axis=0)
    return q.sum(axis=0), moment, q[0], q[1], beta[0], beta[1]


def naive_wheelset_guidance(y, psi, y_rate, psi_rate, speed, r0, b, load_l, load_r, coef_l,
                            coef_r, friction, clearance, flange_k, y0, dy, table):
    """Lateral force ``F_y``, yaw moment ``M_z`` on a wheelset and the lateral rail forces
    ``Q_L, Q_R`` on its wheels (module docstring), for states of any shape broadcast
    together (``coef_l, coef_r``: (..., 4) f11, f22, f23, f33 of each wheel at its load)."""
    return naive_wheelset_guidance_parts(y, psi, y_rate, psi_rate, speed, r0, b, load_l,
                                         load_r, coef_l, coef_r, friction, clearance,
                                         flange_k, y0, dy, table)[:4]
