"""Plan geometry of a horizontally curved girder (docs/CURVES.md "Curved viaduct").

The bridge's plan curvature is given as knots ``((x_0, kappa_0), (x_1, kappa_1), ...)`` of a
piecewise-linear curvature [1/m] of the track centre line in its station x [m] (x = 0 at
the first abutment, positive kappa a left-hand curve, as ``limenv.track.alignment``).
Integrated from x = 0 (heading 0, position 0) it gives the track line's heading psi(x) and
plan position P(x); the girder axis lies the track eccentricity e to the right of it,
G(x) = P(x) - e n(x) with the left normal n = (-sin psi, cos psi, 0). Spans and nodes are
laid out in track station, so the girder of a left-hand curve is the outer one and
(1 + e kappa) longer than its track.

Each node of the girder (and each pier top) carries the frame of the plan curve at its
station: x along the local tangent, y to the left (radial), z up; its rows are those axes
in the global axes (``limenv.bridge.fem.FrameAssembler.add_node``).
"""

from __future__ import annotations

import math

import numpy as np

from limenv import validation as v
from limenv.track.alignment import MAX_CURVATURE as MAX_PLAN_CURVATURE  # the tightest track

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)


def check_plan_curvature(name: str, value, length: float) -> tuple[tuple[float, float], ...]:
    """``value`` as knots ((station, curvature), ...) covering the bridge [0, ``length``] m,
    or () for a straight girder; ValueError naming ``name`` and the accepted range."""
    if value is None or (isinstance(value, tuple | list) and len(value) == 0):
        return ()
    what = (f"{name} must be () (straight) or at least two (station [m], curvature [1/m]) "
            f"pairs with strictly increasing stations covering [0, {length:g}] m and "
            f"|curvature| <= {MAX_PLAN_CURVATURE:g} 1/m")
    try:
        knots = tuple((float(x), float(k)) for x, k in value)
    except (TypeError, ValueError):
        raise ValueError(f"{what}, got {value!r}") from None
    x = np.array([p[0] for p in knots])
    k = np.array([p[1] for p in knots])
    tol = 1e-9 * max(length, 1.0)
    if (len(knots) < 2 or not np.all(np.isfinite(x)) or not np.all(np.isfinite(k))
            or np.any(np.diff(x) <= 0.0) or x[0] > tol or x[-1] < length - tol
            or np.max(np.abs(k)) > MAX_PLAN_CURVATURE):
        raise ValueError(f"{what}, got {value!r}")
    return knots


def is_curved(knots) -> bool:
    """Whether the knots give any curvature (() or all zero: a straight girder)."""
    return any(k != 0.0 for _, k in knots)


def _heading_from_first(x: np.ndarray, k: np.ndarray, s: float) -> float:
    """Heading at s relative to the first knot (exact integral of the linear pieces)."""
    psi = np.concatenate([[0.0], np.cumsum(0.5 * (k[:-1] + k[1:]) * np.diff(x))])
    i = int(np.clip(np.searchsorted(x, s, side="right") - 1, 0, x.size - 2))
    t = s - x[i]
    return float(psi[i] + k[i] * t + 0.5 * (k[i + 1] - k[i]) / (x[i + 1] - x[i]) * t * t)


def heading(knots, s: float) -> float:
    """Heading psi(s) [rad] of the track line relative to x = 0."""
    x = np.array([p[0] for p in knots])
    k = np.array([p[1] for p in knots])
    return _heading_from_first(x, k, s) - _heading_from_first(x, k, 0.0)


def curvature(knots, s: float) -> float:
    """kappa(s) [1/m] of the track line."""
    return float(np.interp(s, [p[0] for p in knots], [p[1] for p in knots]))


def track_points(knots, stations) -> np.ndarray:
    """Plan positions (n, 2) of the track line at the increasing ``stations``, from
    P(0) = 0: the integral of (cos psi, sin psi), 8-point Gauss on every stretch between
    stations and knots (psi is quadratic there: exact to round-off)."""
    stations = np.asarray(stations, dtype=float)
    if stations.size and (stations[0] < 0.0 or np.any(np.diff(stations) < 0.0)):
        raise ValueError("stations must be non-negative and increasing")
    xk = np.array([p[0] for p in knots])
    out = np.zeros((stations.size, 2))
    pos, here = np.zeros(2), 0.0
    for j, s in enumerate(stations):
        breaks = np.concatenate([[here], xk[(xk > here) & (xk < s)], [s]])
        for a, b in zip(breaks[:-1], breaks[1:], strict=True):
            mid, half = 0.5 * (a + b), 0.5 * (b - a)
            psi = np.array([heading(knots, mid + half * g) for g in _GAUSS_X])
            pos = pos + half * np.array([_GAUSS_W @ np.cos(psi), _GAUSS_W @ np.sin(psi)])
        out[j], here = pos, s
    return out


def nodal_frame(psi: float) -> np.ndarray:
    """Rows: the local tangent, left normal and up of the plan curve at heading ``psi``."""
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])


def girder_points(knots, stations, eccentricity: float) -> tuple[np.ndarray, list]:
    """Plan positions (n, 2) of the girder axis, e to the right of the track line, and the
    nodal frames at the ``stations``."""
    v.non_negative("eccentricity", eccentricity)
    track = track_points(knots, stations)
    frames = [nodal_frame(heading(knots, s)) for s in stations]
    girder = np.array([p - eccentricity * f[1, :2] for p, f in zip(track, frames, strict=True)])
    return girder, frames
