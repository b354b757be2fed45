"""Horizontal alignment of the track: curvature and cant along the station.

The alignment is piecewise linear in the curvature ``kappa(x)`` [1/m] and the cant
``h(x)`` [m] between knots: a tangent (both zero), a clothoid transition (both ramped
linearly), a circular curve (both constant), and back. From the curvature follow the
track's heading relative to the first knot ``psi(x) = int kappa`` and its lateral position
``Y(x) = int psi`` in the frame of the first knot (small angles only in differences over a
few metres: ``Y(x + s) - Y(x) - s psi(x)``, the versine of a chord, is what the vehicle
model reads), both exact for the piecewise-linear curvature.

Signs (the simulator axes, docs/MODEL.md: x forward, y left, z up): ``kappa > 0`` is a
left-hand curve (centre towards +y). Cant ``h`` is the height of the right rail above the
left one over the contact-point distance ``2 b0``: positive on a left-hand curve (the outer
rail raised), negative on a right-hand one. The track plane is then rolled by
``-h / (2 b0)`` about x (right-hand rule).

CSV form (as track recording cars deliver it): UTF-8 text, ``#`` comment lines and blank
lines skipped, a header naming the three columns ``station_m,curvature_1_per_m,cant_m``
(in this order), then rows of three finite numbers with strictly increasing station, at
least two rows. The alignment is defined on [first station, last station] only; the
passage must lie inside it (``Scenario.alignment_range``). Errors name the file and line.
"""

from __future__ import annotations

import hashlib
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from limenv import validation as v

CSV_HEADER = ("station_m", "curvature_1_per_m", "cant_m")
MAX_CURVATURE = 1.0 / 50.0  # tightest curve accepted: 50 m radius [1/m]
MAX_CANT = 0.2  # largest cant accepted [m]
MIN_RADIUS = 1.0 / MAX_CURVATURE  # [m]


@dataclass(frozen=True, eq=False)
class Alignment:
    """Knots of a piecewise-linear curvature and cant (module docstring)."""

    x: np.ndarray  # (n,) strictly increasing stations [m]
    kappa: np.ndarray  # (n,) curvature [1/m], positive to the left
    cant: np.ndarray  # (n,) right rail above the left one [m]
    source: str = ""  # where it came from, for messages

    def __post_init__(self) -> None:
        x = np.ascontiguousarray(self.x, dtype=float)
        k = np.ascontiguousarray(self.kappa, dtype=float)
        h = np.ascontiguousarray(self.cant, dtype=float)
        if x.ndim != 1 or x.size < 2 or k.shape != x.shape or h.shape != x.shape:
            raise ValueError("alignment needs at least two knots with one curvature and one "
                             f"cant each, got shapes {x.shape}, {k.shape}, {h.shape}")
        for name, a in (("station", x), ("curvature", k), ("cant", h)):
            if not np.all(np.isfinite(a)):
                raise ValueError(f"alignment {name} must be finite, got {a!r}")
        if np.any(np.diff(x) <= 0.0):
            raise ValueError("alignment stations must be strictly increasing")
        if np.max(np.abs(k)) > MAX_CURVATURE:
            raise ValueError(f"alignment curvature must lie in [-{MAX_CURVATURE:g}, "
                             f"{MAX_CURVATURE:g}] 1/m (radius >= {MIN_RADIUS:g} m), got "
                             f"{float(np.max(np.abs(k))):g}")
        if np.max(np.abs(h)) > MAX_CANT:
            raise ValueError(f"alignment cant must lie in [-{MAX_CANT:g}, {MAX_CANT:g}] m, "
                             f"got {float(np.max(np.abs(h))):g}")
        for name, a in (("x", x), ("kappa", k), ("cant", h)):
            a.flags.writeable = False
            object.__setattr__(self, name, a)
        # heading and lateral position at the knots (exact integrals of the linear pieces)
        s = np.diff(x)
        slope = np.diff(k) / s
        psi = np.concatenate([[0.0], np.cumsum(k[:-1] * s + 0.5 * slope * s * s)])
        y = np.zeros_like(x)
        for i in range(s.size):
            y[i + 1] = y[i] + psi[i] * s[i] + 0.5 * k[i] * s[i] ** 2 + slope[i] * s[i] ** 3 / 6
        object.__setattr__(self, "_slope", slope)
        object.__setattr__(self, "_cant_slope", np.diff(h) / s)
        object.__setattr__(self, "_psi", psi)
        object.__setattr__(self, "_y", y)

    # equality by content: the batch checks that its passages share the alignment
    def _digest(self) -> bytes:
        return hashlib.sha1(self.x.tobytes() + self.kappa.tobytes() + self.cant.tobytes()).digest()

    def __eq__(self, other) -> bool:
        return isinstance(other, Alignment) and self._digest() == other._digest()

    def __hash__(self) -> int:
        return hash(self._digest())

    def __repr__(self) -> str:
        where = f" from {self.source}" if self.source else ""
        return (f"Alignment({self.x.size} knots over [{self.x[0]:g}, {self.x[-1]:g}] m{where}, "
                f"max |kappa| {float(np.max(np.abs(self.kappa))):g} 1/m)")

    @property
    def x_start(self) -> float:
        return float(self.x[0])

    @property
    def x_end(self) -> float:
        return float(self.x[-1])

    @property
    def is_straight(self) -> bool:
        return not (np.any(self.kappa != 0.0) or np.any(self.cant != 0.0))

    def _piece(self, x) -> tuple[np.ndarray, np.ndarray]:
        x = np.asarray(x, dtype=float)
        if x.size and (np.min(x) < self.x[0] or np.max(x) > self.x[-1]):
            raise ValueError(f"alignment{' ' + self.source if self.source else ''} covers "
                             f"[{self.x[0]:g}, {self.x[-1]:g}] m, asked at "
                             f"[{float(np.min(x)):g}, {float(np.max(x)):g}] m")
        i = np.clip(np.searchsorted(self.x, x, side="right") - 1, 0, self.x.size - 2)
        return i, x - self.x[i]

    def curvature(self, x) -> np.ndarray:
        """kappa(x) [1/m]."""
        i, s = self._piece(x)
        return self.kappa[i] + self._slope[i] * s

    def curvature_slope(self, x) -> np.ndarray:
        """d kappa / dx [1/m^2] (of the piece on the right at a knot)."""
        i, _ = self._piece(x)
        return self._slope[i]

    def cant_at(self, x) -> np.ndarray:
        """h(x) [m]."""
        i, s = self._piece(x)
        return self.cant[i] + self._cant_slope[i] * s

    def cant_slope(self, x) -> np.ndarray:
        """dh / dx [-] (of the piece on the right at a knot)."""
        i, _ = self._piece(x)
        return self._cant_slope[i]

    def heading(self, x) -> np.ndarray:
        """psi(x) [rad] relative to the first knot."""
        i, s = self._piece(x)
        return self._psi[i] + self.kappa[i] * s + 0.5 * self._slope[i] * s * s

    def lateral(self, x) -> np.ndarray:
        """Y(x) [m] in the frame of the first knot (module docstring)."""
        i, s = self._piece(x)
        return (self._y[i] + self._psi[i] * s + 0.5 * self.kappa[i] * s * s
                + self._slope[i] * s ** 3 / 6.0)


def single_curve(radius: float, cant: float, transition: float, start: float, arc: float,
                 x_start: float, x_end: float) -> Alignment:
    """One curve: tangent, clothoid transition of ``transition`` [m] ending at ``start``,
    circular arc of radius ``radius`` [m] (positive: left-hand; ``inf``: straight) and
    cant ``cant`` [m] (on the outer rail) over ``arc`` [m], the same transition back,
    tangent; defined on [``x_start``, ``x_end``]."""
    if math.isinf(radius):
        return Alignment(np.array([x_start, x_end]), np.zeros(2), np.zeros(2), "straight")
    k = 1.0 / radius
    h = math.copysign(cant, radius)
    knots = [start - transition, start, start + arc, start + arc + transition]
    if knots[0] <= x_start or knots[-1] >= x_end:
        raise ValueError(f"the curve with its transitions, [{knots[0]:g}, {knots[-1]:g}] m, "
                         f"must lie inside the alignment [{x_start:g}, {x_end:g}] m")
    x, kap, cnt = [x_start], [0.0], [0.0]
    if transition > 0.0:
        x.append(knots[0])
        kap.append(0.0)
        cnt.append(0.0)
    x += [knots[1], knots[2]]
    kap += [k, k]
    cnt += [h, h]
    if transition > 0.0:
        x.append(knots[3])
        kap.append(0.0)
        cnt.append(0.0)
    x.append(x_end)
    kap.append(0.0)
    cnt.append(0.0)
    if transition == 0.0:  # a step in curvature and cant: knots a hair apart
        eps = 1e-6
        x = [x_start, start - eps, start, start + arc, start + arc + eps, x_end]
        kap = [0.0, 0.0, k, k, 0.0, 0.0]
        cnt = [0.0, 0.0, h, h, 0.0, 0.0]
    return Alignment(np.array(x), np.array(kap), np.array(cnt),
                     f"R = {radius:g} m, cant {1e3 * cant:g} mm, transition {transition:g} m")


def load_alignment_csv(path) -> Alignment:
    """Read an alignment CSV (module docstring); errors name the file and line."""
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig")
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{where}: cannot read the alignment: {exc}") from None
    header_seen = False
    rows = []
    for n, line in enumerate(text.splitlines(), start=1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        cells = [c.strip() for c in s.split(",")]
        if not header_seen:
            if tuple(cells) != CSV_HEADER:
                raise ValueError(f"{where}:{n}: the header must be {','.join(CSV_HEADER)}, "
                                 f"got {s!r}")
            header_seen = True
            continue
        if len(cells) != 3:
            raise ValueError(f"{where}:{n}: expected 3 numbers (station, curvature, cant), "
                             f"got {len(cells)}")
        try:
            vals = [float(c) for c in cells]
        except ValueError:
            raise ValueError(f"{where}:{n}: not a number in {s!r}") from None
        if not all(math.isfinite(a) for a in vals):
            raise ValueError(f"{where}:{n}: values must be finite, got {s!r}")
        if rows and vals[0] <= rows[-1][0]:
            raise ValueError(f"{where}:{n}: station {vals[0]:g} m must be greater than the "
                             f"previous one, {rows[-1][0]:g} m")
        if abs(vals[1]) > MAX_CURVATURE:
            raise ValueError(f"{where}:{n}: curvature {vals[1]:g} 1/m outside "
                             f"[-{MAX_CURVATURE:g}, {MAX_CURVATURE:g}] (radius >= "
                             f"{MIN_RADIUS:g} m)")
        if abs(vals[2]) > MAX_CANT:
            raise ValueError(f"{where}:{n}: cant {vals[2]:g} m outside [-{MAX_CANT:g}, "
                             f"{MAX_CANT:g}] m")
        rows.append(vals)
    if not header_seen:
        raise ValueError(f"{where}: no header {','.join(CSV_HEADER)}")
    if len(rows) < 2:
        raise ValueError(f"{where}: an alignment needs at least two rows, got {len(rows)}")
    a = np.array(rows)
    return Alignment(a[:, 0], a[:, 1], a[:, 2], where)


def resolve_alignment(name: str, value) -> Alignment | None:
    """None (the track of ``curve_radius``), an ``Alignment``, or the path of an alignment
    CSV (read here). Errors name ``name``."""
    if value is None or isinstance(value, Alignment):
        return value
    if isinstance(value, str | os.PathLike):
        if not str(value).lower().endswith(".csv"):
            raise ValueError(f"{name} must be the path of an alignment CSV (*.csv), an "
                             f"Alignment or None, got {str(value)!r}")
        try:
            return load_alignment_csv(value)
        except ValueError as exc:
            raise ValueError(f"{name}: {exc}") from None
    raise v.ArgumentTypeError(f"{name} must be None, an Alignment or the path of an alignment "
                              f"CSV, got {type(value).__name__} {value!r}")
