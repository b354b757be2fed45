"""The curve in the step: the alignment's quasi-static inputs at each car's centre
(``limenv.sim.curve``: the table, its columns and the physics)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def _cell(xc, x0, dx, n):
    """Grid cell and weight of ``xc`` on the table's grid (the table covers every car centre
    of the passage; the guard keeps a position at its very ends inside)."""
    s = (xc - x0) / dx
    i = int(s)
    if i < 0:
        i = 0
    if i > n - 2:
        i = n - 2
    return i, s - i


@njit(cache=True, inline="always")
def curve_input(xf, car_off, tab, x0, dx, ubar0, fc0, kappa):
    """Add the curve's change of the condensed car (``ubar0``) and of its force on the
    track (``fc0``) at each car's centre ``xf + car_off[c]``, and set the curvature at each
    wheelset (``kappa``, n_cars x n_ws) for the creep contact."""
    n_cars = ubar0.shape[0]
    nf = ubar0.shape[1]
    ni = fc0.shape[1]
    nws = kappa.shape[1]
    n = tab.shape[0]
    for c in range(n_cars):
        i, w = _cell(xf + car_off[c], x0, dx, n)
        w0 = 1.0 - w
        for j in range(nf):
            ubar0[c, j] += w0 * tab[i, j] + w * tab[i + 1, j]
        for k in range(ni):
            fc0[c, k] += w0 * tab[i, nf + k] + w * tab[i + 1, nf + k]
        for k in range(nws):
            kappa[c, k] = w0 * tab[i, nf + ni + k] + w * tab[i + 1, nf + ni + k]


@njit(cache=True, inline="always")
def curve_outputs(xf, car_off, tab, x0, dx, nf, ni, nws, row, col_obs, n_obs, col_stroke,
                  na):
    """Add the uncompensated acceleration at their stations to the car-body accelerations
    and the frames' offsets to the strokes (both written by ``car_outputs``): the
    accelerations are in the track plane, the strokes the suspension's deflections."""
    n = tab.shape[0]
    base = nf + ni + nws
    for c in range(car_off.shape[0]):
        i, w = _cell(xf + car_off[c], x0, dx, n)
        for o in range(n_obs):
            row[col_obs + c * n_obs + o] += (1.0 - w) * tab[i, base + o] + w * tab[i + 1, base + o]
        for a in range(na):
            k = base + n_obs + a
            row[col_stroke + c * na + a] += (1.0 - w) * tab[i, k] + w * tab[i + 1, k]
