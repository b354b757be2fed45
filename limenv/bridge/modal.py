"""Bridges given by their modes: imports from other FE programs (docs/BRIDGES.md "Your own bridge").

A ``ModalBridge`` holds natural frequencies, modal damping ratios and mass-normalised
mode shapes sampled at stations along the deck axis (the girder's shear-centre line
beneath the track), span by span; ``build()`` turns it into the same ``BridgeModel`` the
frame model gives, which the solver couples to. A scenario takes a ``ModalBridge`` (or the
path of a modes file) as its ``bridge``.

Shapes per station and mode (global axes of docs/MODEL.md: x along the track from the
first abutment, y lateral toward the track side, z up): ``lateral`` Y [m], ``vertical``
Z [m], ``twist`` theta about x [rad], and optionally the slopes ``lateral_slope`` dY/dx and
``vertical_slope`` dZ/dx [-] (the rotations theta_z and -theta_y of an FE node). The track
centre line runs at y = +``track_eccentricity``, the rail head ``rail_height`` above the
axis, exactly as in the frame model: track lateral Y - h4 theta, roll theta, vertical
Z + e theta.

Between stations Y and Z are cubic Hermite polynomials of the values and slopes (as the
frame model's beam elements), theta linear; without slopes, the slopes come from a cubic
spline (not-a-knot) through each span's stations. Each span lists its stations from its
first support to its second, both included; spans are equal, with the same number of
uniformly spaced stations (the solver's shape table has one element length), the first
span starting at x = 0.

Mass normalisation (``phi^T M phi = 1``, M the structure's mass matrix) is declared, not
assumed: give ``modal_mass`` (the generalized mass of each shape as given, kg; the shapes
are divided by its square root) or ``mass_normalised=True``. Given the deck's
``mass_per_length`` (kg/m; with ``polar_inertia`` kg m^2/m about the axis and the centre of
mass ``mass_offset_z`` m above it, if known), each mode's deck share of its unit modal mass
``s = int m (Y^2 + Z^2) - 2 m c_z Y theta + J theta^2 dx`` is checked: the deck is part of
the structure, so ``s <= 1`` for mass-normalised shapes (``MASS_SHARE_TOL`` of slack for a
rounded mass per length), and some deck mode must carry at least ``MIN_DECK_SHARE`` of it.
Shapes scaled otherwise (to a unit peak, in tonnes) fail one of the two.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from limenv import validation as v
from limenv.bridge.config import BoxSectionConfig
from limenv.bridge.fem import GAUSS_W, GAUSS_XI, hermite
from limenv.bridge.model import BridgeModel, TrackShapeTable, _cubic_from_hermite

MASS_SHARE_TOL = 0.02  # a deck share of the unit modal mass above 1.02 is refused [-]
MIN_DECK_SHARE = 0.5  # the largest deck share must reach this [-]
STILL_RTOL = 1e-4  # a mode whose deck-line integrals stay below this fraction of the
# largest of any mode is labelled 'longitudinal' (longitudinal and pier modes) [-]
STATION_RTOL = 1e-6  # relative tolerance of uniform spacing and equal spans [-]
LABELS = ("lateral", "vertical", "torsion", "longitudinal", "pier")
COMPONENTS = ("lateral", "vertical", "twist")
SLOPES = ("lateral_slope", "vertical_slope")


def _digest(*parts) -> str:
    h = hashlib.sha256()
    for p in parts:
        data = np.ascontiguousarray(p).tobytes() if isinstance(p, np.ndarray) else repr(p).encode()
        h.update(len(data).to_bytes(8, "little") + data)
    return h.hexdigest()


@dataclass(frozen=True, eq=False)
class ModalBridge:
    """Imported modes at stations, span by span; ``build()`` gives the ``BridgeModel``.

    Made by ``modal_bridge(...)``, ``load_modes(path)`` or ``from_opensees(...)``, which
    check the data. Equal (and hashed) by its content, ``n_modes`` and ``section``.
    """

    frequencies_hz: np.ndarray  # (n_available,) Hz, ascending
    damping_ratio: np.ndarray  # (n_available,) -
    labels: tuple[str, ...]  # (n_available,) 'lateral', 'vertical', 'torsion', ...
    station_x: np.ndarray  # (n_spans, n_stations) m
    shapes: np.ndarray  # (n_spans, n_stations, 5, n_available): Y, Y', theta, Z, Z'; phi^T M phi = 1
    track_eccentricity: float  # m
    rail_height: float  # m
    n_modes: int | None = None  # the first n_modes are kept (None: all)
    name: str = ""
    deck_mass_share: np.ndarray | None = None  # (n_available,) checked shares, if masses given
    mass_per_length: float | None = None  # kg/m, deck
    section: BoxSectionConfig = field(default_factory=BoxSectionConfig)  # drawings only

    def __post_init__(self) -> None:
        n = int(np.size(self.frequencies_hz))
        zeta = self.damping_ratio
        if not isinstance(zeta, np.ndarray) or zeta.shape != (n,) or not isinstance(
                self.shapes, np.ndarray) or self.shapes.shape[-1] != n:
            raise ValueError("a ModalBridge holds its modes as made by modal_bridge(...); of "
                             "its fields only n_modes (the first modes kept) may be replaced")
        object.__setattr__(self, "n_modes", n if self.n_modes is None
                           else v.integer("n_modes", self.n_modes, 1, n))

    @cached_property
    def digest(self) -> str:
        """SHA-256 of the modal data."""
        return _digest(self.frequencies_hz, self.damping_ratio, self.labels, self.station_x,
                       self.shapes, self.track_eccentricity, self.rail_height)

    def _key(self) -> tuple:
        return (self.digest, self.n_modes, self.section)

    def __eq__(self, other) -> bool:
        return isinstance(other, ModalBridge) and self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @property
    def n_spans(self) -> int:
        return int(self.station_x.shape[0])

    @property
    def span_length(self) -> float:
        return float(self.station_x[0, -1] - self.station_x[0, 0])

    def build(self) -> BridgeModel:
        """The modal model of the first ``n_modes`` modes (cached per bridge)."""
        return _build(self)


def _centre_coef(shapes: np.ndarray, le: float) -> np.ndarray:
    """(n_elem, 3, n, 4) polynomials of (Y, theta, Z) per element from station shapes
    (n_spans, n_st, 5, n): Hermite for Y and Z, linear for theta."""
    H = _cubic_from_hermite(le)
    a, b = shapes[:, :-1], shapes[:, 1:]  # element start and end stations
    n_spans, n_el, _, n = a.shape
    out = np.zeros((n_spans, n_el, 3, n, 4))
    for comp, (val, slope) in ((0, (0, 1)), (2, (3, 4))):
        ends = np.stack([a[:, :, val], a[:, :, slope], b[:, :, val], b[:, :, slope]], axis=-1)
        out[:, :, comp] = ends @ H.T
    out[:, :, 1, :, 0] = a[:, :, 2]
    out[:, :, 1, :, 1] = (b[:, :, 2] - a[:, :, 2]) / le
    return out.reshape(n_spans * n_el, 3, n, 4)


_MODELS: dict = {}


def _build(mb: ModalBridge) -> BridgeModel:
    if mb in _MODELS:
        return _MODELS[mb]
    n = mb.n_modes
    shapes = mb.shapes[..., :n]
    le = float(mb.station_x[0, 1] - mb.station_x[0, 0])
    centre = _centre_coef(shapes, le)
    e, h4 = mb.track_eccentricity, mb.rail_height
    comb = np.array([[1.0, -h4, 0.0], [0.0, 1.0, 0.0], [0.0, e, 1.0]])
    coef = np.einsum("ij,kjnp->kinp", comb, centre)
    L = mb.span_length
    midspan_x = (np.arange(mb.n_spans) + 0.5) * L
    centre_table = TrackShapeTable(le, centre)
    mid = np.array([centre_table.evaluate(x)[[0, 2]] for x in midspan_x])
    omega = 2 * np.pi * mb.frequencies_hz[:n]
    zeta = np.array(mb.damping_ratio[:n])
    eye = np.eye(n)
    arrays = dict(omega=omega, zeta=zeta, damping=2 * zeta * omega, coef=coef, mid=mid,
                  stiff=np.diag(omega**2), track=np.transpose(coef, (0, 1, 3, 2)).copy(),
                  centre_b=np.transpose(centre, (0, 1, 3, 2)).copy(), shapes=shapes.copy(),
                  node_x=np.array(mb.station_x), midspan_x=midspan_x, eye=eye)
    for a in arrays.values():
        a.setflags(write=False)
    mass = {} if mb.mass_per_length is None else {"total": float(mb.mass_per_length)}
    model = BridgeModel(
        frequencies_hz=omega / (2 * np.pi), omega=omega, damping_ratio=zeta,
        modal_damping=arrays["damping"], mode_labels=tuple(mb.labels[:n]),
        length=mb.n_spans * L, span_length=L, n_spans=mb.n_spans, midspan_x=midspan_x,
        track_table=TrackShapeTable(le, coef), midspan_shapes=mid, track_eccentricity=e,
        rail_height=h4, mode_shapes=eye, mass_matrix=eye, stiffness_matrix=arrays["stiff"],
        track_basis=arrays["track"], centre_basis=arrays["centre_b"],
        node_x=arrays["node_x"], node_shapes=arrays["shapes"], mass_per_length=mass,
        calibration={"imported": mb.name or "modes", "sha256": mb.digest})
    if len(_MODELS) > 16:
        _MODELS.clear()
    _MODELS[mb] = model
    return model


def _per_span(name: str, x: np.ndarray, span: np.ndarray) -> tuple[np.ndarray, list]:
    """Station positions (n_spans, n_st) and each span's row indices; refuses layouts the
    solver's one-element-length table cannot hold."""
    spans = np.unique(span)
    if spans[0] != 1 or not np.array_equal(spans, np.arange(1, spans.size + 1)):
        raise ValueError(f"{name}: span must number the spans 1, 2, ..., got {spans.tolist()}")
    rows = [np.flatnonzero(span == s) for s in spans]
    counts = {r.size for r in rows}
    if len(counts) != 1:
        raise ValueError(f"{name}: every span must have the same number of stations, got "
                         f"{[r.size for r in rows]}")
    xs = np.array([x[r] for r in rows])
    if xs.shape[1] < 2:
        raise ValueError(f"{name}: each span needs stations at both supports, got 1")
    d = np.diff(xs, axis=1)
    le = d[0, 0]
    if np.any(d <= 0.0) or np.any(np.abs(d - le) > STATION_RTOL * le):
        raise ValueError(f"{name}: stations must be uniformly spaced and increasing along "
                         f"each span (one element length for the solver's table); spacings "
                         f"{np.unique(np.round(d, 9)).tolist()} m")
    length = xs[:, -1] - xs[:, 0]
    tol = STATION_RTOL * length[0]
    if abs(xs[0, 0]) > tol:
        raise ValueError(f"{name}: the first span must start at x = 0 (the first abutment), "
                         f"got x = {xs[0, 0]:g} m")
    if np.any(np.abs(length - length[0]) > tol):
        raise ValueError(f"{name}: the spans must be equal, got lengths {length.tolist()} m")
    if np.any(np.abs(xs[1:, 0] - xs[:-1, -1]) > tol):
        raise ValueError(f"{name}: each span must start at the support where the previous "
                         f"one ends (x of span starts {xs[:, 0].tolist()})")
    # exactly uniform positions, as the table's element length sets them
    exact = (np.arange(len(rows))[:, None] * (xs.shape[1] - 1) + np.arange(xs.shape[1])) * le
    return exact, rows


def _spline_slopes(xs: np.ndarray, values: np.ndarray, name: str) -> np.ndarray:
    """dvalues/dx at the stations of each span from a not-a-knot cubic spline."""
    from scipy.interpolate import CubicSpline

    if xs.shape[1] < 4:
        raise ValueError(f"{name}: without lateral_slope and vertical_slope each span needs "
                         f"at least 4 stations (a cubic spline through them), got {xs.shape[1]}")
    return np.array([CubicSpline(xs[s], values[s], axis=0)(xs[s], 1) for s in range(len(xs))])


def _deck_share(shapes: np.ndarray, le: float, m: float, J: float, cz: float) -> np.ndarray:
    """int m (Y^2 + Z^2) - 2 m cz Y theta + J theta^2 dx per mode (4-point Gauss per element:
    exact for the cubic shapes)."""
    a, b = shapes[:, :-1], shapes[:, 1:]
    total = np.zeros(shapes.shape[-1])
    for xi, w in zip(GAUSS_XI, GAUSS_W, strict=True):
        h = hermite(xi, le)
        Y = h[0] * a[:, :, 0] + h[1] * a[:, :, 1] + h[2] * b[:, :, 0] + h[3] * b[:, :, 1]
        Z = h[0] * a[:, :, 3] + h[1] * a[:, :, 4] + h[2] * b[:, :, 3] + h[3] * b[:, :, 4]
        T = (1 - xi) * a[:, :, 2] + xi * b[:, :, 2]
        total += w * le * (m * (Y**2 + Z**2) - 2 * m * cz * Y * T + J * T**2).sum(axis=(0, 1))
    return total


def _labels(shapes: np.ndarray, le: float, radius: float) -> tuple[str, ...]:
    """'lateral', 'vertical' or 'torsion' by the largest of int Y^2, int Z^2, int (r theta)^2;
    'longitudinal' for a mode without motion of the deck line to speak of (below STILL_RTOL of the largest
    such integral of any mode: longitudinal and pier modes)."""
    parts = [_deck_share(shapes * mask[None, None, :, None], le, 1.0, 0.0, 0.0)
             for mask in (np.array([1, 1, 0, 0, 0.0]), np.array([0, 0, 0, 1, 1.0]))]
    parts.append(_deck_share(shapes, le, 0.0, radius**2, 0.0))
    parts = np.array(parts)
    still = parts.max(axis=0) <= STILL_RTOL * parts.max()
    return tuple("longitudinal" if s else ("lateral", "vertical", "torsion")[int(i)]
                 for i, s in zip(np.argmax(parts, axis=0), still, strict=True))


def _array(name: str, value, shape: tuple) -> np.ndarray:
    a = np.asarray(value, dtype=float)
    if a.shape != shape:
        raise ValueError(f"{name} must have shape {shape}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be finite")
    return a


def modal_bridge(*, x, span, lateral, vertical, twist, frequencies_hz, damping_ratio,
                 track_eccentricity: float, rail_height: float, lateral_slope=None,
                 vertical_slope=None, modal_mass=None, mass_normalised: bool = False,
                 mass_per_length: float | None = None, polar_inertia: float = 0.0,
                 mass_offset_z: float = 0.0, labels=None, name: str = "",
                 n_modes: int | None = None) -> ModalBridge:
    """A ``ModalBridge`` from station data (module docstring): ``x``, ``span`` (1-based)
    per station row; ``lateral``, ``vertical``, ``twist`` (and the slopes) of shape
    (n_rows, n_modes); ``frequencies_hz``, ``damping_ratio`` (or one ratio for all),
    ``modal_mass`` and ``labels`` per mode. Every array is checked; a ValueError names it."""
    f = np.asarray(frequencies_hz, dtype=float).ravel()
    n = f.size
    if n == 0 or not np.all(np.isfinite(f)) or np.any(f <= 0.0) or np.any(np.diff(f) < 0.0):
        raise ValueError(f"frequencies_hz must be positive, finite and ascending, got {f}")
    zeta = np.broadcast_to(np.asarray(damping_ratio, dtype=float), (n,)).copy()
    if np.any(~np.isfinite(zeta)) or np.any(zeta < 0.0) or np.any(zeta >= 1.0):
        raise ValueError(f"damping_ratio must be in [0, 1) per mode, got {zeta}")
    x = np.asarray(x, dtype=float).ravel()
    rows = x.size
    span_ix = np.asarray(span).ravel()
    if span_ix.shape != (rows,) or not np.issubdtype(span_ix.dtype, np.integer) and not np.all(
            span_ix == np.round(span_ix)):
        raise ValueError(f"span must hold one span number per station ({rows}), got "
                         f"{span_ix.shape}")
    comps = {c: _array(c, val, (rows, n)) for c, val in
             (("lateral", lateral), ("vertical", vertical), ("twist", twist))}
    xs, groups = _per_span("stations", x, span_ix.astype(np.int64))
    if (lateral_slope is None) != (vertical_slope is None):
        raise ValueError("give both lateral_slope and vertical_slope, or neither")
    per = {c: np.array([comps[c][g] for g in groups]) for c in comps}
    if lateral_slope is None:
        slopes = [_spline_slopes(xs, per[c], c) for c in ("lateral", "vertical")]
    else:
        slopes = [np.array([_array(s, val, (rows, n))[g] for g in groups])
                  for s, val in zip(SLOPES, (lateral_slope, vertical_slope), strict=True)]
    shapes = np.stack([per["lateral"], slopes[0], per["twist"], per["vertical"], slopes[1]],
                      axis=2)
    if (modal_mass is None) == (not mass_normalised):
        raise ValueError("mass normalisation: give modal_mass (the generalized mass of each "
                         "shape as given) or declare mass_normalised=True, exactly one")
    if modal_mass is not None:
        mm = _array("modal_mass", np.ravel(modal_mass), (n,))
        if np.any(mm <= 0.0):
            raise ValueError(f"modal_mass must be > 0 per mode, got {mm}")
        shapes = shapes / np.sqrt(mm)
    le = float(xs[0, 1] - xs[0, 0])
    e = v.non_negative("track_eccentricity", track_eccentricity)
    h4 = v.non_negative("rail_height", rail_height)
    share = None
    if mass_per_length is not None:
        m = v.positive("mass_per_length", mass_per_length)
        J = v.non_negative("polar_inertia", polar_inertia)
        share = _deck_share(shapes, le, m, J, float(mass_offset_z))
        _check_shares(share)
        share.setflags(write=False)
    if labels is None:
        radius = (np.sqrt(polar_inertia / mass_per_length) if mass_per_length else 0.0)
        labels = _labels(shapes, le, radius)
    labels = tuple(str(s) for s in np.ravel(labels))
    if len(labels) != n or any(s not in LABELS for s in labels):
        raise ValueError(f"labels must name each of the {n} modes, one of {', '.join(LABELS)}; "
                         f"got {labels}")
    for a in (f, zeta, xs, shapes):
        a.setflags(write=False)
    return ModalBridge(frequencies_hz=f, damping_ratio=zeta, labels=labels, station_x=xs,
                       shapes=shapes, track_eccentricity=e, rail_height=h4, n_modes=n_modes,
                       name=str(name), deck_mass_share=share,
                       mass_per_length=None if mass_per_length is None else float(mass_per_length))


def _check_shares(share: np.ndarray) -> None:
    over = np.flatnonzero(share > 1.0 + MASS_SHARE_TOL)
    if over.size:
        k = int(over[0])
        raise ValueError(
            f"mass normalisation: mode {k + 1} puts {share[k]:.4g} of a unit modal mass in "
            f"the deck alone (at most 1 + {MASS_SHARE_TOL:g}): its shape is not mass-"
            f"normalised (phi^T M phi = 1); give modal_mass for the shapes as they are")
    if share.max() < MIN_DECK_SHARE:
        raise ValueError(
            f"mass normalisation: no mode puts {MIN_DECK_SHARE:g} of its unit modal mass in "
            f"the deck (largest share {share.max():.4g}, mode {int(np.argmax(share)) + 1}): "
            f"the shapes are too small for mass-normalised ones, or mass_per_length is")
