"""Configuration of the elevated bridge (paper Sec. 3.1, Fig. 7; docs/MODEL.md "Bridge").

Defaults are the paper's case: three simply supported 29.9 m spans on two 10 m
piers, a trapezoidal single-cell prestressed-concrete box girder 1.7 m deep,
9.3 m wide at the top and 3.99 m at the bottom, 76.0 kN/m secondary load carried
as added mass, 40 modes with 2 % damping.

The paper gives no plate thicknesses. docs/MODEL.md infers from the paper's deck
deflections (4.11 mm crush, 2.69 mm tare at f1 = 3.16 Hz) a total girder mass of
about 21 t/m, i.e. about 5.1 m^2 of concrete at 2600 kg/m^3 next to the 7.75 t/m
of secondary load. The default plates below (0.26 m slabs, 0.24 m mean
cantilevers, 0.42 m webs, haunches at the four web junctions) give 5.09 m^2 and
20.98 t/m; the web spacing at the top slab (5.4 m) inclines the webs about 32
degrees from the vertical. At a fixed first frequency the girder EI scales with
the mass (EI = m (2 f1 L^2 / pi)^2), so the static deflection under a given train
scales with 1/m: a lighter 18.9 t/m section would give about 11 % more deflection.

All lengths in m, forces in N, masses in kg, moduli in Pa.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from limenv import validation as v
from limenv.bridge.plan import check_plan_curvature, is_curved

DAMPING_MODELS = ("modal", "rayleigh")
MODAL_BASES = ("frame", "span")


@dataclass(frozen=True)
class BoxSectionConfig:
    """Thin-walled trapezoidal single-cell box girder, described on wall midlines."""

    height: float = 1.7  # m, total girder depth (paper Sec. 3.1)
    top_width: float = 9.3  # m, deck width including cantilevers (paper Sec. 3.1)
    bottom_width: float = 3.99  # m, outer width of the bottom slab (paper Sec. 3.1)
    web_top_spacing: float = 5.4  # m, distance between web midlines at the top slab (inferred)
    top_thickness: float = 0.26  # m, top slab between the webs (inferred)
    cantilever_thickness: float = 0.24  # m, mean thickness of the deck cantilevers (inferred)
    bottom_thickness: float = 0.26  # m, bottom slab (inferred)
    web_thickness: float = 0.42  # m, each web (inferred)
    top_haunch_width: float = 1.0  # m, horizontal leg of each top haunch triangle (inferred)
    top_haunch_depth: float = 0.30  # m, vertical leg of each top haunch triangle (inferred)
    bottom_haunch_width: float = 0.30  # m, horizontal leg of each bottom haunch (inferred)
    bottom_haunch_depth: float = 0.30  # m, vertical leg of each bottom haunch (inferred)
    density: float = 2600.0  # kg/m^3, prestressed concrete (docs/MODEL.md)

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        for name in ("height", "top_width", "bottom_width", "web_top_spacing", "top_thickness",
                     "cantilever_thickness", "bottom_thickness", "web_thickness", "density"):
            v.positive(f"section.{name}", getattr(self, name))
        for name in ("top_haunch_width", "top_haunch_depth", "bottom_haunch_width",
                     "bottom_haunch_depth"):
            v.non_negative(f"section.{name}", getattr(self, name))
        v.in_range("section.web_top_spacing", self.web_top_spacing, 0.0, self.top_width,
                   lo_open=True, hi_open=True)
        v.in_range("section.web_thickness", self.web_thickness, 0.0, self.bottom_width,
                   lo_open=True, hi_open=True)
        v.in_range("section.top_thickness + section.bottom_thickness",
                   self.top_thickness + self.bottom_thickness, 0.0, self.height,
                   lo_open=True, hi_open=True)


@dataclass(frozen=True)
class PierConfig:
    """Solid rectangular reinforced-concrete pier, fixed at its base."""

    height: float = 10.0  # m, base to bearing level (paper Sec. 3.1)
    depth: float = 2.0  # m, section dimension along the track (assumed)
    width: float = 2.5  # m, section dimension across the track; start value of the lateral calibration
    elastic_modulus: float = 3.25e10  # Pa, C40 concrete (assumed)
    poisson_ratio: float = 0.2  # -, concrete
    density: float = 2500.0  # kg/m^3, reinforced concrete
    n_elements: int = 4  # -, beam elements per pier

    def __post_init__(self) -> None:
        self.validate()

    def validate(self) -> None:
        for name in ("height", "depth", "width", "elastic_modulus", "density"):
            v.positive(f"pier.{name}", getattr(self, name))
        v.in_range("pier.poisson_ratio", self.poisson_ratio, -1.0, 0.5, lo_open=True, hi_open=True)
        v.integer("pier.n_elements", self.n_elements, 1)


@dataclass(frozen=True)
class BridgeConfig:
    """The whole bridge: spans, girder, piers, bearings, modes and damping.

    Bearings (docs/MODEL.md): each span has a fixed end (longitudinal, lateral and
    vertical translation and torsion tied to the support) at its start and a
    sliding end (longitudinal translation free) at its end; bending rotations
    are released at both. Abutments are rigid, pier bases fixed.
    """

    n_spans: int = 3  # -, simply supported spans (paper Sec. 3.1)
    span_length: float = 29.9  # m, support to support (paper Sec. 3.1)
    elements_per_span: int = 10  # -, girder beam elements per span
    section: BoxSectionConfig = field(default_factory=BoxSectionConfig)
    pier: PierConfig = field(default_factory=PierConfig)
    girder_elastic_modulus: float = 3.45e10  # Pa, C50 concrete; start value of the vertical calibration
    girder_poisson_ratio: float = 0.2  # -, concrete
    secondary_load: float = 76.0e3  # N/m, superimposed dead load, carried as mass (paper Sec. 3.1)
    secondary_height: float = 0.25  # m, centroid of the secondary mass above the deck top (assumed)
    gravity: float = 9.81  # m/s^2, converts the secondary load to mass
    track_eccentricity: float = 2.05  # m, track centre line at y = +e from the girder axis (Table 1)
    rail_height: float = 1.125  # m, rail head above the girder shear centre, h4 (Table 1)
    n_modes: int = 40  # -, modes kept for modal superposition (paper Sec. 3.3)
    damping_model: str = "modal"  # 'modal' (same ratio in every mode) or 'rayleigh'
    damping_ratio: float = 0.02  # -, per mode, or at the two Rayleigh anchors (paper Sec. 3.3)
    rayleigh_upper_hz: float | None = None  # Hz, upper Rayleigh anchor; None: highest kept mode
    calibrate: bool = True  # tune girder E and pier width to the two target frequencies
    target_vertical_hz: float = 3.16  # Hz, first vertical girder frequency (paper Sec. 3.3)
    target_lateral_hz: float = 3.05  # Hz, first lateral girder frequency (paper Sec. 3.3)
    # plan curvature of the track line over the bridge (limenv.bridge.plan): knots
    # ((station m, curvature 1/m), ...) of a piecewise-linear curvature covering [0, n_spans
    # span_length], positive left-hand; (): a straight girder. The girder lies on that plan
    # curve, e to the right of the track, with the straight girder's calibrated materials
    plan_curvature: tuple[tuple[float, float], ...] = ()
    # Long viaducts (limenv.bridge.viaduct), left out of repr (and of the cache keys made
    # from it): 'frame' the modes of the whole frame; 'span' per-span modal groups, the
    # n_modes lowest modes of one span on half piers, the same in every span, of which the
    # step integrates only the spans under and next to the train
    modal_basis: str = field(default="frame", repr=False)
    # 'span' basis: the spans (1-based) whose midspan response is an output; None: every span
    monitor_spans: tuple[int, ...] | None = field(default=None, repr=False)
    # 'span' basis: False integrates every span at every step (the reference of the window)
    window: bool = field(default=True, repr=False)

    def __post_init__(self) -> None:
        self.validate()
        object.__setattr__(self, "plan_curvature", check_plan_curvature(
            "plan_curvature", self.plan_curvature, self.n_spans * self.span_length))
        object.__setattr__(self, "n_modes", int(self.n_modes))  # 40.0, np.int64(40) -> 40
        if self.monitor_spans is not None:
            object.__setattr__(self, "monitor_spans", tuple(int(k) for k in self.monitor_spans))

    @property
    def n_piers(self) -> int:
        """Intermediate piers (the end supports are abutments)."""
        return self.n_spans - 1

    @property
    def n_free_dofs(self) -> int:
        """Unconstrained DOFs of the frame model (6 per node less the bearing ties)."""
        # per span: 6 (n + 1) nodal DOFs less 4 ties at the fixed and 3 at the sliding end
        girder = self.n_spans * (6 * self.elements_per_span - 1)
        return girder + self.n_piers * 6 * self.pier.n_elements

    def _check_n_modes(self) -> None:
        """An integer up to the frame's free DOFs; the lower bound, the deck's first vertical
        mode, needs the modes and is checked when the model is built (limenv.bridge.model)."""
        hi = self.n_free_dofs
        try:
            v.integer("n_modes", self.n_modes, 1, hi)
        except v.ArgumentTypeError:
            raise
        except ValueError as exc:
            if "must be an integer in" not in str(exc):
                raise
            raise ValueError(f"n_modes must be an integer from the number of the deck's first "
                             f"vertical mode (4 on the default bridge; `limenv bridge` lists "
                             f"the modes) to {hi} (the frame model's free DOFs), got "
                             f"{self.n_modes!r}") from None

    def validate(self) -> None:
        v.integer("n_spans", self.n_spans, 1)
        v.positive("span_length", self.span_length)
        v.integer("elements_per_span", self.elements_per_span, 1)
        v.positive("girder_elastic_modulus", self.girder_elastic_modulus)
        v.non_negative("secondary_load", self.secondary_load)
        v.positive("gravity", self.gravity)
        v.in_range("girder_poisson_ratio", self.girder_poisson_ratio, -1.0, 0.5,
                   lo_open=True, hi_open=True)
        v.non_negative("secondary_height", self.secondary_height)
        v.non_negative("track_eccentricity", self.track_eccentricity)
        v.non_negative("rail_height", self.rail_height)
        self._check_n_modes()
        v.one_of("damping_model", self.damping_model, DAMPING_MODELS)
        v.in_range("damping_ratio", self.damping_ratio, 0.0, 1.0, hi_open=True)
        if self.rayleigh_upper_hz is not None:
            v.positive("rayleigh_upper_hz", self.rayleigh_upper_hz)
        v.positive("target_vertical_hz", self.target_vertical_hz)
        v.positive("target_lateral_hz", self.target_lateral_hz)
        v.one_of("modal_basis", self.modal_basis, MODAL_BASES)
        check_plan_curvature("plan_curvature", self.plan_curvature,
                             self.n_spans * self.span_length)
        if is_curved(self.plan_curvature) and self.modal_basis != "frame":
            raise ValueError("plan_curvature (a curved girder) needs modal_basis='frame': the "
                             "per-span modal groups assume identical straight spans")
        if not isinstance(self.window, bool):
            raise v.ArgumentTypeError(f"window must be True or False, got {self.window!r}")
        if self.monitor_spans is not None:
            spans = tuple(self.monitor_spans)
            if not spans or any(isinstance(k, bool) or int(k) != k or not 1 <= k <= self.n_spans
                                for k in spans) or len(set(spans)) != len(spans):
                raise ValueError(f"monitor_spans must list distinct span numbers from 1 to "
                                 f"n_spans = {self.n_spans}, got {self.monitor_spans!r}")
            if self.modal_basis == "frame" and spans != tuple(range(1, self.n_spans + 1)):
                raise ValueError("monitor_spans applies to modal_basis='span'; the frame basis "
                                 "outputs every span")
        if not isinstance(self.section, BoxSectionConfig):
            raise ValueError(f"section must be a BoxSectionConfig, got {type(self.section).__name__}")
        if not isinstance(self.pier, PierConfig):
            raise ValueError(f"pier must be a PierConfig, got {type(self.pier).__name__}")
