"""Modal model of the bridge: frame FE, calibration, modes and track-line tables.

``build_bridge(cfg)`` assembles the 3-D frame of docs/MODEL.md (girders per span on
bearings, piers fixed at the base, rigid abutments), calibrates it to the
paper's first vertical and lateral frequencies, solves the generalized
eigenproblem with ``scipy.linalg.eigh`` and samples the mass-normalized modes
along the track line. ``uniform_beam_bridge(...)`` gives the same model type
for one isolated simply supported Euler-Bernoulli span (verification cases).

Geometry: x along the track from the first abutment, the girder axis through the
section's shear centre at y = 0; the track centre line at y = +e, the rail head
h4 above the shear centre. Girder ends are tied to the support through a rigid
vertical arm from the pier top (bearing level) to the girder axis. With a
``plan_curvature`` the girder lies on the plan curve instead (``limenv.bridge.curved``:
chord elements, nodal frames along the local tangent), x the track station; the tables
read the same local DOFs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cache, lru_cache

import numpy as np
import scipy.linalg
import scipy.sparse

from limenv._blas import single_threaded_blas
from limenv.bridge import cache as disk
from limenv.bridge.config import BridgeConfig
from limenv.bridge.curved import curved_frame, span_bearings
from limenv.bridge.fem import BeamProperties, FrameAssembler
from limenv.bridge.plan import is_curved
from limenv.bridge.section import SectionProperties, box_girder_properties, pier_properties
from limenv.validation import integer, non_negative, positive

COMPONENTS = ("lateral", "roll", "vertical")  # track_table components 0, 1, 2
# mode labels: the DOF group holding the largest share of the kinetic energy
GROUPS = ("longitudinal", "lateral", "vertical", "torsion", "pier")
_GROUP_INDEX = {g: i for i, g in enumerate(GROUPS)}
_DOF_GROUP = {0: "longitudinal", 1: "lateral", 2: "vertical", 3: "torsion", 4: "vertical",
              5: "lateral"}
# Modes whose track-line amplitude is below this fraction of the largest one carry no load
# from any wheel or motor (the longitudinal and pier modes: round-off only); the solver
# leaves them out.
UNCOUPLED_MODE_RTOL = 1e-10


def _cubic_from_hermite(length: float) -> np.ndarray:
    """Matrix taking (f1, f1', f2, f2') to monomial coefficients (c0..c3) in s on [0, L]."""
    L = length
    return np.array([[1.0, 0.0, 0.0, 0.0],
                     [0.0, 1.0, 0.0, 0.0],
                     [-3 / L**2, -2 / L, 3 / L**2, -1 / L],
                     [2 / L**3, 1 / L**2, -2 / L**3, 1 / L**2]])


@dataclass(frozen=True)
class TrackShapeTable:
    """Mode shapes along the track as cubic polynomials per element.

    ``coef[k, c, n, :]`` are the coefficients (c0..c3) of component c (0 lateral
    at the rail head Y - h4*theta, 1 roll theta, 2 vertical at the track
    Z + e*theta) of mode n on element k, in s = x - k*element_length.
    """

    element_length: float  # m
    coef: np.ndarray  # (n_elem, 3, n_modes, 4)

    @property
    def length(self) -> float:
        return self.element_length * self.coef.shape[0]

    def evaluate(self, x: float, deriv: int = 0) -> np.ndarray:
        """Components (3, n_modes) at x (d^deriv/dx^deriv); zero off the bridge."""
        integer("deriv", deriv, 0, 3)
        n_elem = self.coef.shape[0]
        if not 0.0 <= x <= self.length:
            return np.zeros(self.coef.shape[1:3])
        k = min(int(x // self.element_length), n_elem - 1)
        s = x - k * self.element_length
        out = np.zeros(self.coef.shape[1:3])
        for p in range(deriv, 4):  # d^d/ds^d of c_p s^p = p!/(p-d)! c_p s^(p-d)
            out += math.perm(p, deriv) * self.coef[k, :, :, p] * s ** (p - deriv)
        return out


def track_coupling(coef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per mode of the track-line coefficients ``coef`` (n_elem, 3, n_modes, 4): whether it
    has amplitude on the track line, and whether it has lateral or roll amplitude there."""
    amp = np.abs(coef).max(axis=(0, 3))  # (3 components, n_modes)
    tol = UNCOUPLED_MODE_RTOL * amp.max()
    return amp.max(axis=0) > tol, (amp[0] > tol) | (amp[1] > tol)


@dataclass(frozen=True)
class BridgeModel:
    """Modal model of the bridge, assembled once from a config (read-only arrays).

    Mode shapes are mass-normalized: ``mode_shapes.T @ mass_matrix @ mode_shapes = I``
    in the free coordinates of the frame model.
    """

    frequencies_hz: np.ndarray  # (n_modes,) Hz
    omega: np.ndarray  # (n_modes,) rad/s
    damping_ratio: np.ndarray  # (n_modes,) -
    modal_damping: np.ndarray  # (n_modes,) 1/s, 2 zeta_n omega_n
    mode_labels: tuple[str, ...]
    length: float  # m, track length on the bridge (x = 0 at the first abutment)
    span_length: float  # m
    n_spans: int
    midspan_x: np.ndarray  # (n_spans,) m
    track_table: TrackShapeTable
    midspan_shapes: np.ndarray  # (n_spans, 2, n_modes): girder axis (lateral Y, vertical Z)
    track_eccentricity: float  # m, e
    rail_height: float  # m, h4
    mode_shapes: np.ndarray  # (n_free, n_modes)
    mass_matrix: np.ndarray  # (n_free, n_free) kg, kg m, kg m^2
    stiffness_matrix: np.ndarray  # (n_free, n_free)
    track_basis: np.ndarray  # (n_elem, 3, 4, n_free): track polynomials per free coordinate
    centre_basis: np.ndarray  # (n_elem, 3, 4, n_free): girder axis (Y, theta, Z) polynomials
    node_x: np.ndarray  # (n_spans, n_e + 1) m, girder nodes along the track
    node_shapes: np.ndarray  # (n_spans, n_e + 1, 5, n_modes): (Y, dY/dx, theta, Z, dZ/dx) at nodes
    section: SectionProperties | None = None
    mass_per_length: dict = field(default_factory=dict)  # kg/m: girder, secondary, total
    calibration: dict = field(default_factory=dict)  # knob name -> value
    mode_fractions: np.ndarray | None = None  # (n_modes, 5) kinetic-energy shares by group

    @property
    def n_modes(self) -> int:
        return int(self.omega.size)

    @property
    def on_track_line(self) -> np.ndarray:
        """(n_modes,) bool: the modes with amplitude on the track line, the ones the solver
        keeps (the others, longitudinal and pier modes, carry no load from the train)."""
        return track_coupling(self.track_table.coef)[0]

    def track_interpolation(self, x: float, deriv: int = 0) -> np.ndarray:
        """Rows (3, n_free) mapping free coordinates to the track components at x.

        A force vector (lateral, roll moment, vertical) applied on the track at
        x has the generalized load ``track_interpolation(x).T @ f``.
        """
        table = TrackShapeTable(self.track_table.element_length,
                                np.transpose(self.track_basis, (0, 1, 3, 2)))
        return table.evaluate(x, deriv)

    def summary(self, n_modes: int | None = None) -> dict:
        """Plain-data description for ``limenv bridge --json`` (see limenv.cli.bridge)."""
        n = self.n_modes if n_modes is None else min(n_modes, self.n_modes)
        on_track = self.on_track_line
        out = {
            "n_spans": self.n_spans,
            "span_length_m": self.span_length,
            "length_m": self.length,
            "n_modes": self.n_modes,
            "n_track_line_modes": int(on_track.sum()),
            "n_free_dofs": int(self.mass_matrix.shape[0]),
            "track_eccentricity_m": self.track_eccentricity,
            "rail_height_m": self.rail_height,
            "damping_ratio": [float(z) for z in self.damping_ratio[:n]],
            "modes": [{"index": i + 1, "frequency_hz": float(self.frequencies_hz[i]),
                       "label": self.mode_labels[i], "on_track_line": bool(on_track[i])}
                      for i in range(n)],
            "mass_per_length_kg_m": dict(self.mass_per_length),
            "calibration": dict(self.calibration),
        }
        if self.section is not None:
            s = self.section
            out["section"] = {"area_m2": s.area, "I_y_m4": s.I_y, "I_z_m4": s.I_z, "J_m4": s.J,
                              "centroid_z_m": s.centroid_z, "shear_centre_z_m": s.shear_centre_z}
        return out


def _freeze(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


def _eigenpairs(K: np.ndarray, M: np.ndarray, n_modes: int) -> dict[str, np.ndarray]:
    """Lowest n_modes eigenvalues and eigenvectors of K phi = w^2 M phi (eigh normalizes
    them to M), with one BLAS thread."""
    with single_threaded_blas():
        w2, phi = scipy.linalg.eigh(K, M)  # all pairs (divide and conquer, to round-off)
    return {"w2": w2[:n_modes], "phi": phi[:, :n_modes]}


def _cached_eigenpairs(K: np.ndarray, M: np.ndarray, n_modes: int) -> dict[str, np.ndarray]:
    """``_eigenpairs`` through the disk cache, keyed on the bytes of K and M."""
    layout = f"{K.shape} {M.shape} {K.dtype} {M.dtype} {n_modes}"
    key = disk.entry_key("modes", layout, np.ascontiguousarray(K).tobytes(),
                         np.ascontiguousarray(M).tobytes())
    return disk.load_or_compute("modes", key, ("w2", "phi"),
                                lambda: _eigenpairs(K, M, n_modes))


def _solve_modes(K: np.ndarray, M: np.ndarray, n_modes: int, *,
                 cached: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Lowest n_modes of K phi = w^2 M phi, mass-normalized (eigh normalizes to M);
    ``cached``: through the disk cache (``limenv.bridge.cache``)."""
    pairs = (_cached_eigenpairs if cached else _eigenpairs)(K, M, n_modes)
    w2, phi = pairs["w2"], pairs["phi"]
    # a sign convention makes the shapes reproducible: largest entry positive
    signs = np.sign(phi[np.argmax(np.abs(phi), axis=0), np.arange(phi.shape[1])])
    return np.sqrt(np.clip(w2, 0.0, None)), phi * signs


@dataclass(frozen=True)
class _Frame:
    """Assembled (unsolved) frame model in free coordinates."""

    K: np.ndarray
    M: np.ndarray
    T: scipy.sparse.csr_matrix
    M_full: np.ndarray
    groups: np.ndarray  # (n_full,) group index: 0 long., 1 lat., 2 vert., 3 torsion, 4 pier
    girder_nodes: tuple[tuple[int, ...], ...]  # node numbers of each span, in x order
    element_length: float
    # a curved girder (limenv.bridge.curved): d s_girder / d x per element and per girder
    # node, scaling the slope DOFs to slopes along the track station; None: straight
    element_stretch: np.ndarray | None = None
    node_stretch: np.ndarray | None = None




def _girder_beam(cfg: BridgeConfig, sec: SectionProperties, E: float) -> BeamProperties:
    """Girder + secondary load about the shear-centre axis (docs/MODEL.md: mass with rotary inertia)."""
    rho = cfg.section.density
    m_g = rho * sec.area
    m_s = cfg.secondary_load / cfg.gravity
    z_sc = sec.shear_centre_z
    z_s = cfg.section.height + cfg.secondary_height
    # girder polar inertia about the shear centre (parallel axes), secondary load
    # spread uniformly over the deck width at its centroid height
    J_g = rho * (sec.I_y + sec.I_z + sec.area * (sec.centroid_z - z_sc) ** 2)
    J_s = m_s * (cfg.section.top_width**2 / 12.0 + (z_s - z_sc) ** 2)
    m = m_g + m_s
    cz = (m_g * (sec.centroid_z - z_sc) + m_s * (z_s - z_sc)) / m
    G = E / (2.0 * (1.0 + cfg.girder_poisson_ratio))
    return BeamProperties(EA=E * sec.area, EI_y=E * sec.I_y, EI_z=E * sec.I_z, GJ=G * sec.J,
                          mass=m, polar_inertia=J_g + J_s, mass_offset_z=cz)


def _pier_beam(cfg: BridgeConfig, width: float) -> BeamProperties:
    p = cfg.pier
    s = pier_properties(p, width)
    G = p.elastic_modulus / (2.0 * (1.0 + p.poisson_ratio))
    return BeamProperties(EA=p.elastic_modulus * s.area, EI_y=p.elastic_modulus * s.I_y,
                          EI_z=p.elastic_modulus * s.I_z, GJ=G * s.J, mass=p.density * s.area,
                          polar_inertia=p.density * (s.I_y + s.I_z))


def _centre_basis(girder_nodes: list[list[int]], n_full: int, le: float,
                  stretch: np.ndarray | None = None) -> np.ndarray:
    """Polynomials of (Y, theta, Z) of the girder axis per element as maps of full DOFs;
    ``stretch``: of a curved girder, d s_girder / d x per element (the chord's Hermite
    functions taken to the element's station length)."""
    H = _cubic_from_hermite(le)
    rows = []
    for nodes in girder_nodes:
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            B = np.zeros((3, 4, n_full))
            # Y: values u_y, slopes theta_z; Z: values u_z, slopes -theta_y
            for comp, (dv, ds, sgn) in ((0, (1, 5, 1.0)), (2, (2, 4, -1.0))):
                idx = [6 * a + dv, 6 * a + ds, 6 * b + dv, 6 * b + ds]
                scale = np.array([1.0, sgn, 1.0, sgn])
                if stretch is not None:
                    scale = scale * np.array([1.0, stretch[len(rows)], 1.0, stretch[len(rows)]])
                for j in range(4):
                    B[comp, :, idx[j]] += H[:, j] * scale[j]
            B[1, 0, 6 * a + 3] = 1.0  # twist linear along the element
            B[1, 1, 6 * a + 3] = -1.0 / le
            B[1, 1, 6 * b + 3] = 1.0 / le
            rows.append(B)
    return np.array(rows)


def _assemble(cfg: BridgeConfig, sec: SectionProperties, E: float, pier_width: float,
              unit: bool = False) -> _Frame:
    """The frame of ``cfg``; ``unit``: one span of a viaduct instead, on a half pier at
    each end (``limenv.bridge.viaduct``: stiffness and mass halved, the other half carries
    the neighbouring span)."""
    fa = FrameAssembler()
    girder = _girder_beam(cfg, sec, E)
    pier = _pier_beam(cfg, pier_width)
    n_spans = cfg.n_spans
    supports = range(1, cfg.n_spans)
    if unit:
        pier = replace(pier, EA=0.5 * pier.EA, EI_y=0.5 * pier.EI_y, EI_z=0.5 * pier.EI_z,
                       GJ=0.5 * pier.GJ, mass=0.5 * pier.mass,
                       polar_inertia=0.5 * pier.polar_inertia)
        n_spans = 1
        supports = range(2)
    n_e = cfg.elements_per_span
    le = cfg.span_length / n_e
    z_axis = cfg.pier.height + sec.shear_centre_z
    if is_curved(cfg.plan_curvature):
        lay = curved_frame(fa, cfg, girder, pier, z_axis, n_spans, supports)
        return _frame_of(fa, lay.girder_nodes, lay.pier_nodes, le, lay.element_stretch,
                         lay.node_stretch)
    # pier tops (bearing level) at the intermediate supports
    pier_tops, pier_nodes = {}, []
    for j in supports:
        x = j * cfg.span_length
        nodes = [fa.add_node((x, 0.0, cfg.pier.height * i / cfg.pier.n_elements))
                 for i in range(cfg.pier.n_elements + 1)]
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            fa.add_element(a, b, pier)
        fa.fix(nodes[0], range(6))
        pier_tops[j] = nodes[-1]
        pier_nodes += nodes
    girder_nodes = []
    for s in range(n_spans):
        x0 = s * cfg.span_length
        nodes = [fa.add_node((x0 + i * le, 0.0, z_axis)) for i in range(n_e + 1)]
        for a, b in zip(nodes[:-1], nodes[1:], strict=True):
            fa.add_element(a, b, girder)
        girder_nodes.append(nodes)
        span_bearings(fa, nodes, s, pier_tops)
    return _frame_of(fa, girder_nodes, pier_nodes, le)


def _frame_of(fa: FrameAssembler, girder_nodes, pier_nodes, le: float,
              element_stretch: np.ndarray | None = None,
              node_stretch: np.ndarray | None = None) -> _Frame:
    """Assemble ``fa`` and reduce it to the free coordinates."""
    K, M, T = fa.assemble()
    groups = np.array([_GROUP_INDEX[_DOF_GROUP[d % 6]] for d in range(fa.n_full)])
    for nd in pier_nodes:
        groups[6 * nd:6 * nd + 6] = _GROUP_INDEX["pier"]
    return _Frame(K=_reduce(K, T), M=_reduce(M, T), T=T, M_full=M, groups=groups,
                  girder_nodes=tuple(map(tuple, girder_nodes)), element_length=le,
                  element_stretch=element_stretch, node_stretch=node_stretch)




def _reduce(A: np.ndarray, T) -> np.ndarray:
    """T^T A T for the sparse constraint map T, as a dense symmetric array."""
    R = np.asarray(T.T @ (T.T @ A).T)
    return 0.5 * (R + R.T)


def _fractions(frame: _Frame, phi: np.ndarray) -> np.ndarray:
    """Kinetic-energy share of each DOF group per mode, (n_modes, 5)."""
    full = frame.T @ phi
    energy = full * (frame.M_full @ full)
    out = np.zeros((phi.shape[1], len(GROUPS)))
    for g in range(len(GROUPS)):
        out[:, g] = energy[frame.groups == g].sum(axis=0)
    return out / out.sum(axis=1, keepdims=True)


def _labels(fractions: np.ndarray) -> tuple[str, ...]:
    return tuple(GROUPS[i] for i in np.argmax(fractions, axis=1))


def _first(frame: _Frame, labels: tuple[str, ...], n_search: int = 12) -> tuple[float, ...]:
    """Frequencies (Hz) of the lowest mode with each label (NaN if none in n_search)."""
    n = min(n_search, frame.K.shape[0])
    omega, phi = _solve_modes(frame.K, frame.M, n)
    found = _labels(_fractions(frame, phi))
    return tuple(float(omega[found.index(label)] / (2 * np.pi)) if label in found else np.nan
                 for label in labels)


def calibrate(cfg: BridgeConfig, unit: bool = False) -> tuple[float, float]:
    """Girder E [Pa] and pier width [m] meeting the first vertical and lateral targets
    (``unit``: those of one span on half piers, ``limenv.bridge.viaduct``).

    Cached on the fields that change the frequencies (not modes kept, damping, track). A
    curved girder takes the straight girder's knobs (the targets are those of the paper's
    straight bridge): the calibration runs with ``plan_curvature`` = ().
    """
    base = replace(cfg, n_modes=1, damping_model="modal", damping_ratio=0.0,
                   rayleigh_upper_hz=None, track_eccentricity=0.0, rail_height=0.0,
                   calibrate=True, plan_curvature=())
    if unit:
        base = replace(base, n_spans=1, modal_basis="frame", monitor_spans=None, window=True)
    return _calibrate(base, unit)


@lru_cache(maxsize=32)
def _calibrate(cfg: BridgeConfig, unit: bool = False) -> tuple[float, float]:
    """``_solve_calibration`` through the disk cache, keyed on ``repr(cfg)``."""

    def solve() -> dict[str, np.ndarray]:
        with single_threaded_blas():
            E, width = _solve_calibration(cfg, unit)
        return {"girder_elastic_modulus": np.array(E), "pier_width": np.array(width)}

    names = ("girder_elastic_modulus", "pier_width")
    key = repr(cfg) if not unit else "span on half piers " + repr(cfg)
    out = disk.load_or_compute("calibration", disk.entry_key("calibration", key), names,
                               solve)
    return float(out[names[0]]), float(out[names[1]])


def _solve_calibration(cfg: BridgeConfig, unit: bool = False) -> tuple[float, float]:
    """Girder E [Pa] and pier width [m] meeting the first vertical and lateral targets.

    Scaling estimates (f ~ sqrt(E) for the girder bending, f ~ width^1.5 for the
    pier sway) bring both knobs within 1e-4; then brentq on each knob with the
    other held, alternated until both frequencies are within 1e-7 relative (the
    knobs interact only weakly; eigenvalue round-off is about 1e-9).
    """
    import scipy.optimize  # here: a warm process reads the calibration from the disk cache
    sec = box_girder_properties(cfg.section)
    f_v, f_l = cfg.target_vertical_hz, cfg.target_lateral_hz

    @cache
    def first(e_mod: float, width: float) -> tuple[float, float]:
        return _first(_assemble(cfg, sec, e_mod, width, unit), ("vertical", "lateral"))

    def residual(which: int, e_mod: float, width: float) -> float:
        f = first(e_mod, width)[which]
        if np.isnan(f):
            name = ("target_vertical_hz", "target_lateral_hz")[which]
            raise ValueError(f"{name} cannot be reached: no {('vertical', 'lateral')[which]} "
                             f"mode among the lowest modes at girder E = {e_mod:.4g} Pa, "
                             f"pier width = {width:.4g} m")
        return f / (f_v, f_l)[which] - 1.0

    def vert(e_mod: float, width: float) -> float:
        return residual(0, e_mod, width)

    def lat(width: float, e_mod: float) -> float:
        return residual(1, e_mod, width)

    def polish(f, x0: float, arg: float, ratio: float, lo: float, hi: float, name: str) -> float:
        while True:  # bracket grown geometrically around the estimate, within [lo, hi]
            a, b = max(lo, x0 / ratio), min(hi, x0 * ratio)
            if f(a, arg) * f(b, arg) <= 0.0:
                return scipy.optimize.brentq(f, a, b, args=(arg,), xtol=1e-9 * x0, rtol=1e-9)
            if a == lo and b == hi:
                raise ValueError(f"{name} cannot be reached with the calibration knob in "
                                 f"[{lo:.4g}, {hi:.4g}]")
            ratio = ratio**2

    E, width = cfg.girder_elastic_modulus, cfg.pier.width
    lo_w, hi_w = 0.2 * cfg.pier.depth, 5.0 * cfg.pier.depth
    for _ in range(30):
        rv, rl = vert(E, width), lat(width, E)
        if max(abs(rv), abs(rl)) < 1e-4:
            break
        E /= (1.0 + rv) ** 2
        width = min(max(width / (1.0 + rl) ** (2 / 3), lo_w), hi_w)
    for _ in range(20):
        E = polish(vert, E, width, 1.0002, 0.05 * E, 20.0 * E, "target_vertical_hz")
        width = polish(lat, width, E, 1.0002, lo_w, hi_w, "target_lateral_hz")
        if abs(vert(E, width)) < 1e-7:
            return float(E), float(width)
    raise ValueError("calibration did not converge; check target_vertical_hz / target_lateral_hz")


def _damping(cfg_ratio: float, model: str, omega: np.ndarray, labels, upper_hz) -> np.ndarray:
    """Damping ratio per mode: constant, or Rayleigh through two anchor frequencies."""
    if model == "modal":
        return np.full(omega.shape, cfg_ratio)
    w1 = omega[labels.index("vertical")] if "vertical" in labels else omega[0]
    w2 = omega[-1] if upper_hz is None else 2 * np.pi * upper_hz
    if np.isclose(w1, w2):
        raise ValueError("rayleigh_upper_hz must differ from the first vertical frequency")
    # C = a M + b K with zeta = a / (2 w) + b w / 2 at w1 and w2
    a = 2 * cfg_ratio * w1 * w2 / (w1 + w2)
    b = 2 * cfg_ratio / (w1 + w2)
    return a / (2 * omega) + b * omega / 2


def _model_from_frame(frame: _Frame, omega, phi, zeta, labels, *, n_spans, span_length, e, h4,
                      section=None, mass_per_length=None, calibration=None,
                      fractions=None) -> BridgeModel:
    centre = np.asarray(
        (frame.T.T @ _centre_basis(frame.girder_nodes, frame.T.shape[0], frame.element_length,
                                   frame.element_stretch)
         .reshape(-1, frame.T.shape[0]).T).T).reshape(-1, 3, 4, frame.T.shape[1])
    # track line: lateral at the rail head Y - h4 theta, roll, vertical at y = +e: Z + e theta
    comb = np.array([[1.0, -h4, 0.0], [0.0, 1.0, 0.0], [0.0, e, 1.0]])
    track = np.einsum("ij,kjpf->kipf", comb, centre)
    coef = np.einsum("kipf,fn->kinp", track, phi)
    table = TrackShapeTable(element_length=frame.element_length, coef=coef)
    midspan_x = (np.arange(n_spans) + 0.5) * span_length
    centre_table = TrackShapeTable(frame.element_length, np.einsum("kipf,fn->kinp", centre, phi))
    mid = np.array([centre_table.evaluate(x)[[0, 2]] for x in midspan_x])
    damping = 2 * zeta * omega
    # nodal DOFs straight from the full mode vectors: Y = u_y, Y' = theta_z, Z = u_z, Z' = -theta_y
    full = frame.T @ phi
    nodes = np.array(frame.girder_nodes)
    node_shapes = np.stack([full[6 * nodes + d] * sgn for d, sgn in
                            ((1, 1.0), (5, 1.0), (3, 1.0), (2, 1.0), (4, -1.0))], axis=2)
    if frame.node_stretch is not None:  # slopes per metre of girder -> per metre of station
        node_shapes[:, :, [1, 4]] *= frame.node_stretch[:, :, None, None]
    node_x = (np.arange(n_spans)[:, None] * span_length
              + np.arange(nodes.shape[1])[None, :] * frame.element_length)
    _freeze(omega, phi, zeta, damping, midspan_x, coef, mid, frame.K, frame.M, track, centre,
            node_x, node_shapes)
    return BridgeModel(
        frequencies_hz=omega / (2 * np.pi), omega=omega, damping_ratio=zeta,
        modal_damping=damping, mode_labels=tuple(labels), length=n_spans * span_length,
        span_length=span_length, n_spans=n_spans, midspan_x=midspan_x, track_table=table,
        midspan_shapes=mid, track_eccentricity=e, rail_height=h4, mode_shapes=phi,
        mass_matrix=frame.M, stiffness_matrix=frame.K, track_basis=track, centre_basis=centre,
        node_x=node_x, node_shapes=node_shapes,
        section=section, mass_per_length=mass_per_length or {}, calibration=calibration or {},
        mode_fractions=fractions)


@lru_cache(maxsize=32)
def build_bridge(cfg: BridgeConfig | None = None) -> BridgeModel:
    """Assemble, calibrate (if ``cfg.calibrate``) and solve the bridge; cached per config.

    ``cfg.modal_basis = 'span'``: the viaduct of per-span modal groups
    (``limenv.bridge.viaduct.ViaductModel``)."""
    cfg = BridgeConfig() if cfg is None else cfg
    if cfg.modal_basis == "span":
        from limenv.bridge.viaduct import viaduct_model

        return viaduct_model(cfg)
    return frame_model(cfg)


def frame_model(cfg: BridgeConfig, unit: bool = False) -> BridgeModel:
    """The frame's modal model (``unit``: of one span on half piers, whatever
    ``cfg.n_spans``; ``limenv.bridge.viaduct``)."""
    sec = box_girder_properties(cfg.section)
    if cfg.calibrate:
        E, width = calibrate(cfg, unit)
    else:
        E, width = cfg.girder_elastic_modulus, cfg.pier.width
    frame = _assemble(cfg, sec, E, width, unit)
    omega, phi = _solve_modes(frame.K, frame.M, cfg.n_modes, cached=True)
    fractions = _fractions(frame, phi)
    labels = _labels(fractions)
    if "vertical" not in labels:
        _refuse_without_vertical_mode(frame, cfg.n_modes)
    zeta = _damping(cfg.damping_ratio, cfg.damping_model, omega, labels, cfg.rayleigh_upper_hz)
    girder = _girder_beam(cfg, sec, E)
    m_s = cfg.secondary_load / cfg.gravity
    calibration = {"girder_elastic_modulus_Pa": E, "pier_width_m": width,
                   "target_vertical_hz": cfg.target_vertical_hz,
                   "target_lateral_hz": cfg.target_lateral_hz, "calibrated": cfg.calibrate}
    _freeze(fractions)
    return _model_from_frame(
        frame, omega, phi, zeta, labels, n_spans=1 if unit else cfg.n_spans,
        span_length=cfg.span_length,
        e=cfg.track_eccentricity, h4=cfg.rail_height, section=sec,
        mass_per_length={"girder": girder.mass - m_s, "secondary": m_s, "total": girder.mass},
        calibration=calibration, fractions=fractions)


def _refuse_without_vertical_mode(frame: _Frame, n_modes: int) -> None:
    """Raise the ValueError for a mode set without vertical (deck bending) mode, naming the
    smallest ``n_modes`` that has one."""
    omega, phi = _solve_modes(frame.K, frame.M, frame.K.shape[0])
    labels = _labels(_fractions(frame, phi))
    kept = ", ".join(f"{i + 1} {labels[i]} {omega[i] / (2 * np.pi):.2f} Hz"
                     for i in range(n_modes))
    if "vertical" not in labels:
        raise ValueError(f"n_modes: the structure has no vertical mode (modes {kept})")
    first = labels.index("vertical")
    raise ValueError(
        f"n_modes = {n_modes} keeps no vertical bending mode of the deck (modes: {kept}), "
        f"so the deck would hardly deflect under the train; the first vertical mode is mode "
        f"{first + 1} ({omega[first] / (2 * np.pi):.3f} Hz): n_modes must be at least "
        f"{first + 1}")


def uniform_beam_bridge(length: float, EI: float, mass_per_length: float, n_elem: int = 20,
                        n_modes: int = 10, damping_ratio: float = 0.0) -> BridgeModel:
    """One simply supported Euler-Bernoulli span on rigid supports, vertical modes only.

    Track components: vertical = beam deflection, lateral and roll zero (e = h4 = 0).
    """
    positive("length", length)
    positive("EI", EI)
    positive("mass_per_length", mass_per_length)
    integer("n_elem", n_elem, 1)
    integer("n_modes", n_modes, 1, 2 * n_elem)
    non_negative("damping_ratio", damping_ratio)
    fa = FrameAssembler()
    le = length / n_elem
    nodes = [fa.add_node((i * le, 0.0, 0.0)) for i in range(n_elem + 1)]
    props = BeamProperties(EA=1.0, EI_y=EI, EI_z=1.0, GJ=1.0, mass=mass_per_length,
                           polar_inertia=1.0)
    for a, b in zip(nodes[:-1], nodes[1:], strict=True):
        fa.add_element(a, b, props)
    for nd in nodes:
        fa.fix(nd, [0, 1, 3, 5])  # in-plane bending only: w and theta_y stay
    fa.fix(nodes[0], [2])
    fa.fix(nodes[-1], [2])
    K, M, T = fa.assemble()
    groups = np.array([_GROUP_INDEX[_DOF_GROUP[d % 6]] for d in range(fa.n_full)])
    frame = _Frame(K=_reduce(K, T), M=_reduce(M, T), T=T, M_full=M, groups=groups,
                   girder_nodes=(tuple(nodes),), element_length=le)
    omega, phi = _solve_modes(frame.K, frame.M, n_modes)
    zeta = np.full(n_modes, float(damping_ratio))
    return _model_from_frame(frame, omega, phi, zeta, ("vertical",) * n_modes, n_spans=1,
                             span_length=float(length), e=0.0, h4=0.0,
                             mass_per_length={"total": float(mass_per_length)})


def with_calibration(cfg: BridgeConfig) -> BridgeConfig:
    """The config with the calibrated knobs written in and calibration switched off."""
    E, width = calibrate(cfg)
    return replace(cfg, girder_elastic_modulus=E, pier=replace(cfg.pier, width=width),
                   calibrate=False)
