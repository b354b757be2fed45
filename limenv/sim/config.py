"""Scenario of one passage: the train, its speed, the track and the integration."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, fields, replace

import numpy as np

from limenv import validation as v
from limenv.bridge import BridgeConfig
from limenv.bridge.plan import is_curved
from limenv.bridge.source import resolve_bridge
from limenv.track import MeasuredProfile
from limenv.track.alignment import MAX_CANT, MIN_RADIUS, Alignment, resolve_alignment, single_curve
from limenv.track.shortwave import CONTACT_PATCH_LENGTH, SHORT_WAVE_NAMES, get_short_wave
from limenv.track.source import resolve_irregularity
from limenv.vehicle import LOAD_CASES, VehicleConfig
from limenv.vehicle.contact import HertzContact
from limenv.vehicle.guidance import CreepContact

LIM_TOL = 1e-7  # default LIM fixed-point tolerance, relative to the design force (3 mN) [-]

# Irregularity spectrum of the paper case (see docs/PAPER-CASE.md "Track and contact of the
# paper case").
DEFAULT_SPECTRUM = "china_ballastless"
MAX_RUN_LENGTH = 10e3  # longest run-in, run-out and fade-in [m] (the sampled track grows with them)
MIN_DT = 1e-6  # shortest physics step accepted [s], far below any the model needs
SHORTEST_WAVELENGTH = 0.02  # shortest band edge accepted [m]: below the contact patch (11 mm)
# the patch filter leaves nothing of such waves, and the table would need sub-mm steps

MAX_SPEED_KMH = 400.0  # fastest train speed accepted [km/h]
MAX_CARS = 64  # longest train accepted [cars]
MAX_WAVELENGTH = 1e4  # longest band edge accepted [m]
MAX_PATCH_LENGTH = 0.05  # longest contact patch accepted [m] (the wheel's is about 11 mm)
MAX_DT = 0.01  # longest physics step accepted [s]
MAX_LIM_TOL = 1e-3  # loosest LIM fixed-point tolerance accepted [-]

DEFAULT_BAND = (1.0, 80.0)  # wavelength band of the spectral samples when band is None [m]
TRACK_GRID_STEP = 0.05  # wheelset irregularity table spacing for band[0] >= 0.3 m [m]
TRACK_GRID_POINTS_PER_WAVELENGTH = 6  # finer tables keep this many points per band[0] [-]


def passage_steps(distance: float, speed: float, dt: float) -> int:
    """Physics steps of a passage whose front axle travels ``distance`` [m] at ``speed``
    [m/s] in steps of ``dt`` [s]: the last step ends at or past the distance. The one
    passage length of the package (``Scenario.n_steps``, ``BatchSimulator.n_steps``, the
    environment's episodes)."""
    return int(math.ceil(distance / speed / dt - 1e-9))


# -- the checks of the scenario's fields ---------------------------------------------------
# Each takes the parameter's name (for the message: a field here, the keyword argument that
# sets it elsewhere, e.g. the environment's ``sim_dt``) and its value, raises ValueError
# (``ArgumentTypeError`` for a wrong type) naming the parameter and the accepted range, and
# returns the value as the plain Python value the scenario keeps.

def check_speed_kmh(name: str, value) -> float:
    """A train speed in (0, 400] km/h."""
    return v.in_range(name, value, 0.0, MAX_SPEED_KMH, lo_open=True)


def check_load(name: str, value) -> str:
    """A load case of ``LOAD_CASES``."""
    return str(v.one_of(name, value, LOAD_CASES))


def check_band(name: str, value) -> tuple[float, float] | None:
    """None, or a (shortest, longest) wavelength band with 0.02 <= shortest < longest <= 1e4 m."""
    if value is None:
        return None
    lo, hi = v.pair(name, value, "(shortest, longest) wavelength in m or None")
    lo = v.in_range(f"{name}[0]", lo, SHORTEST_WAVELENGTH, MAX_WAVELENGTH)
    hi = v.in_range(f"{name}[1]", hi, lo, MAX_WAVELENGTH, lo_open=True)
    return lo, hi


def check_run_length(name: str, value) -> float:
    """A run-in, run-out or fade-in length in [0, 1e4] m."""
    return v.in_range(name, value, 0.0, MAX_RUN_LENGTH)


def check_dt(name: str, value) -> float:
    """A physics time step in [1e-6, 0.01] s."""
    return v.in_range(name, value, MIN_DT, MAX_DT)


def check_curve_radius(name: str, value) -> float:
    """A curve radius: inf (straight track) or |R| >= 50 m, positive to the left."""
    x = v._real(value)
    r = math.inf if x is not None and float(x) == math.inf else v._finite(name, value)
    if not math.isinf(r) and abs(r) < MIN_RADIUS:
        raise ValueError(f"{name} must be inf (straight track) or a radius with |R| >= "
                         f"{MIN_RADIUS:g} m (positive: left-hand curve), got {value!r}")
    return float(r)


def check_cant_mm(name: str, value) -> float:
    """A cant on the outer rail in [0, 200] mm."""
    return v.in_range(name, value, 0.0, 1e3 * MAX_CANT)


def _flag(name: str, value) -> bool:
    if not isinstance(value, bool | np.bool_):
        raise v.ArgumentTypeError(f"{name} must be True or False, got {value!r}")
    return bool(value)


def _check_contact(name: str, value) -> str:
    """A contact model of ``limenv.sim.contacts``' registry."""
    from limenv.sim.contacts import check_contact  # the contacts import the vehicle models

    return check_contact(name, value)


def _instance_of(cls: type) -> Callable[[str, object], object]:
    def check(name: str, value):
        if not isinstance(value, cls):
            raise v.ArgumentTypeError(f"{name} must be a {cls.__name__}, "
                                      f"got {type(value).__name__}")
        return value
    return check


def _contact_modes() -> tuple[str, ...]:
    from limenv.sim.contacts import CONTACT_MODES  # the contacts import the vehicle models

    return tuple(CONTACT_MODES)


# -- what the configuration knows of each field --------------------------------------------

KINDS = ("number", "integer", "name", "flag", "band", "config")


@dataclass(frozen=True)
class FieldSpec:
    """Everything the configuration knows of one ``Scenario`` field, declared once beside
    it (``dataclasses.field(metadata={"spec": ...})``): the check, the kind and unit of the
    value, the help text, the name that sets it in each entry point and whether every
    passage of a batch shares it. ``FIELD_CHECKS``, the environment's scenario keywords,
    ``SHARED_FIELDS``, the sweep keys and the options of ``limenv simulate`` are made
    from these.

    ``kind``: 'number', 'integer', 'name' (a string, with ``choices`` when they are a
    fixed set), 'flag' (True/False), 'band' (a (shortest, longest) pair or None) or
    'config' (a nested configuration dataclass, set field by field: ``KEY=VALUE`` on
    the command line, ``<sweep><KEY>`` in a sweep file; one with a ``file`` form also
    from a file: ``--FIELD PATH [KEY=VALUE ...]``, the sweep key ``<field>``).
    """

    check: Callable[[str, object], object]
    kind: str
    unit: str  # unit of the value ('-': dimensionless; '': a name, a flag or a config)
    help: str
    env: str = ""  # keyword of LimBridge-v0 ('': the field's name)
    cli: str = ""  # option of ``limenv simulate`` ('': --field-name)
    sweep: str | None = None  # sweep key (None: the field's name); of a config, the prefix
    # of its sub-keys (None: '<field>.')
    shared: bool = False  # every passage of a batch shares it (``SHARED_FIELDS``)
    choices: Callable[[], tuple[str, ...]] | None = None  # the accepted names ('name')
    file: str = ""  # of a config: what a file that gives it is ('': none); the check reads
    # it from a path, the command line takes the path before the KEY=VALUE pairs and the
    # sweeps take it under the field's name
    name: str = ""  # the field (filled in from the dataclass)

    @property
    def env_keyword(self) -> str:
        return self.env or self.name

    @property
    def cli_flag(self) -> str:
        return self.cli or "--" + self.name.replace("_", "-")

    @property
    def sweep_key(self) -> str:
        """The sweep key of a scalar field, or the prefix of a config's sub-keys."""
        if self.sweep is not None:
            return self.sweep
        return f"{self.name}." if self.kind == "config" else self.name


def _field(spec: FieldSpec, default=MISSING, factory=MISSING):
    if spec.kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {spec.kind!r}")
    return field(default=default, default_factory=factory, metadata={"spec": spec})


_KM_H, _M, _S = "km/h", "m", "s"


@dataclass(frozen=True)
class Scenario:
    """One passage of an ``n_cars`` LIM train over the bridge at constant speed.

    The front axle starts ``run_in`` before the first abutment; the passage ends when the
    last axle is ``run_out`` past the last abutment. The irregularity fades in with a
    raised-cosine window over ``taper`` metres ahead of the front axle's start, so the
    cars start in static equilibrium on a perfect track.

    ``irregularity`` is a spectrum name (a new random sample per seed), or a measured
    profile: a ``MeasuredProfile`` or the path of a profile CSV (read here, so the field
    then holds the ``MeasuredProfile``). A profile is the same for every seed, is used
    with the wavelengths it has unless ``band`` is given, and must cover the stretch of
    track the passage runs on (``profile_range``); x = 0 is the first abutment.

    A spectral sample covers the wavelength ``band`` (None: 1-80 m) and may add the
    short-wave component ``short_wave`` (``limenv.track.shortwave``; needs band[0] below
    1 m), which then covers band[0]-1 m in place of the long-wave spectrum; the sample,
    long waves included, is then filtered by the contact patch of length
    ``contact_patch_length``. The wheelset table's step is ``track_grid_step``.

    ``contact`` is the wheel-rail contact: 'rigid' (paper Eq. 12, each wheelset follows
    deck plus irregularity), 'hertz' (free wheelsets on Hertz springs over a rail mass on
    its pads, with the data of ``hertz``; limenv.vehicle.contact) or 'creep' ('hertz' with
    the wheelsets' lateral and yaw motion guided by creep, gravitational and flange forces,
    with the data of ``creep``; limenv.vehicle.creep_car).
    """

    speed_kmh: float = _field(FieldSpec(
        check_speed_kmh, "number", _KM_H, "train speed (paper design speed 70)", cli="--speed"),
        70.0)
    load: str = _field(FieldSpec(
        check_load, "name", "", "load case 'AW0' (tare) or 'AW2' (crush)",
        choices=lambda: tuple(LOAD_CASES)), "AW2")
    n_cars: int = _field(FieldSpec(
        lambda name, value: v.integer(name, value, 1, MAX_CARS), "integer", "-",
        f"cars in the train, 1-{MAX_CARS} (paper Sec. 3.1: 4)", cli="--cars", shared=True), 4)
    irregularity: str | MeasuredProfile = _field(FieldSpec(
        resolve_irregularity, "name", "",
        "irregularity: a spectrum name ('none': a perfect track) or a measured profile "
        "(MeasuredProfile or the path of a profile CSV)"), DEFAULT_SPECTRUM)
    band: tuple[float, float] | None = _field(FieldSpec(
        check_band, "band", _M, "irregularity wavelength band (shortest, longest); None: "
        "1-80 m for a spectrum, a measured profile unfiltered"), None)
    short_wave: str = _field(FieldSpec(
        lambda name, value: str(v.one_of(name, value, SHORT_WAVE_NAMES)), "name", "",
        "short-wave component added below 1 m, with the contact-patch filter ('none', "
        "'sato', ...; needs band[0] below 1 m)", choices=lambda: tuple(SHORT_WAVE_NAMES)),
        "none")
    contact_patch_length: float = _field(FieldSpec(
        lambda name, value: v.in_range(name, value, 0.0, MAX_PATCH_LENGTH), "number", _M,
        f"length 2a of the contact-patch filter of the short waves, 0-{MAX_PATCH_LENGTH:g}"),
        CONTACT_PATCH_LENGTH)
    run_in: float = _field(FieldSpec(
        check_run_length, "number", _M, "front axle distance before the bridge at t = 0",
        shared=True), 60.0)
    run_out: float = _field(FieldSpec(
        check_run_length, "number", _M, "last axle distance past the bridge at the end",
        shared=True), 20.0)
    taper: float = _field(FieldSpec(
        check_run_length, "number", _M, "irregularity fade-in length", shared=True), 20.0)
    dt: float = _field(FieldSpec(
        check_dt, "number", _S, f"physics time step, {MIN_DT:g}-{MAX_DT:g} (paper Sec. 3.3: "
        "0.001)", env="sim_dt", shared=True), 1e-3)
    actuator_tau: float = _field(FieldSpec(
        v.non_negative, "number", _S, "first-order lag of the active actuators (0: none)",
        shared=True), 0.0)
    lim_tol: float = _field(FieldSpec(
        lambda name, value: v.in_range(name, value, 0.0, MAX_LIM_TOL, lo_open=True), "number",
        "-", f"LIM fixed-point tolerance relative to the design force, in (0, {MAX_LIM_TOL:g}]",
        shared=True), LIM_TOL)
    plate_follows_track: bool = _field(FieldSpec(
        _flag, "flag", "", "the reaction plate follows the track's geometry: its long waves, "
        "not the railhead's short waves (see docs/CURVES.md)", shared=True), True)
    tilt_gravity: bool = _field(FieldSpec(
        _flag, "flag", "", "gravity on the tilted bodies: the gravitational stiffness of the "
        "preloaded suspension and LIM attraction, and the wheel forces in the track plane "
        "(False: constant vertical loads only, the earlier model)", shared=True), True)
    contact: str = _field(FieldSpec(
        _check_contact, "name", "",
        "wheel-rail contact model, one of the registry limenv.sim.contacts (each model's "
        "summary: limenv.sim.contacts.CONTACTS[name].summary)", shared=True,
        choices=_contact_modes), "rigid")
    hertz: HertzContact = _field(FieldSpec(
        _instance_of(HertzContact), "config", "",
        "normal contact and track layer data of 'hertz' and 'creep' (HertzContact)",
        shared=True), factory=HertzContact)
    creep: CreepContact = _field(FieldSpec(
        _instance_of(CreepContact), "config", "",
        "tangential contact data of 'creep' (CreepContact)", shared=True),
        factory=CreepContact)
    bridge: BridgeConfig = _field(FieldSpec(
        resolve_bridge, "config", "", "the bridge (BridgeConfig, ModalBridge, or a bridge or "
        "modes file: docs/BRIDGES.md \"Your own bridge\")", sweep="", shared=True,
        file="bridge file (YAML), modes file (.npz, .csv) or shipped name ('paper')"),
        factory=BridgeConfig)
    vehicle: VehicleConfig = _field(FieldSpec(
        _instance_of(VehicleConfig), "config", "",
        "the car (VehicleConfig; its LIM model vehicle.lim is shared by a batch)"),
        factory=VehicleConfig)
    curve_radius: float = _field(FieldSpec(
        check_curve_radius, "number", _M, "radius of one curve over the bridge, positive "
        f"left-hand, |R| >= {MIN_RADIUS:g} (inf: straight track; limenv.track.alignment)",
        shared=True), math.inf)
    cant: float = _field(FieldSpec(
        check_cant_mm, "number", "mm", f"cant of that curve on its outer rail, 0-"
        f"{1e3 * MAX_CANT:g}", shared=True), 0.0)
    transition: float = _field(FieldSpec(
        check_run_length, "number", _M, "clothoid transitions of that curve before and after "
        "the bridge (curvature and cant ramped linearly; at most run_in)", shared=True), 0.0)
    alignment: Alignment | None = _field(FieldSpec(
        resolve_alignment, "name", "", "alignment CSV of station [m], curvature [1/m], cant "
        "[m] (limenv.track.alignment), in place of curve_radius", shared=True), None)
    curved_girder: bool = _field(FieldSpec(
        _flag, "flag", "", "on a curved alignment the bridge's girder follows the track's plan "
        "curvature over the bridge (BridgeConfig.plan_curvature, docs/CURVES.md; a bridge "
        "given its own plan_curvature or imported modes is used as given); False: a "
        "straight girder under the curved track, the earlier model", shared=True), True)

    def __post_init__(self) -> None:
        # numpy scalars, Fractions, lists -> plain values; a profile path is read once,
        # here, and the field then holds the MeasuredProfile
        for name, check in FIELD_CHECKS.items():
            object.__setattr__(self, name, check(name, getattr(self, name)))
        self._validate_together()

    def validate(self) -> None:
        """Raise ``ValueError`` (``ArgumentTypeError`` for a wrong type) naming a bad field."""
        for name, check in FIELD_CHECKS.items():
            check(name, getattr(self, name))
        self._validate_together()

    def _validate_together(self) -> None:
        """The checks that involve several fields."""
        self._validate_short_waves()
        if self.profile is not None:
            self._check_profile_coverage()
        self._validate_curve()

    def _validate_curve(self) -> None:
        straight = math.isinf(self.curve_radius)
        if self.alignment is not None and not (straight and self.cant == 0.0
                                               and self.transition == 0.0):
            raise ValueError("alignment gives the whole track geometry: leave curve_radius "
                             "(inf), cant (0) and transition (0) unset with it")
        if straight and (self.cant != 0.0 or self.transition != 0.0):
            raise ValueError(f"cant ({self.cant:g} mm) and transition ({self.transition:g} m) "
                             "belong to a curve: set curve_radius too")
        if not straight and self.transition > self.run_in:
            raise ValueError(f"transition = {self.transition:g} m must be at most run_in = "
                             f"{self.run_in:g} m: the train starts on the tangent")
        if self.alignment is not None:
            lo, hi = self.alignment_range()
            a = self.alignment
            if a.x_start > lo or a.x_end < hi:
                raise ValueError(f"alignment {a.source} covers [{a.x_start:g}, {a.x_end:g}] m,"
                                 f" but this passage needs [{lo:g}, {hi:g}] m (x = 0 at the "
                                 "first abutment)")
        if (self.curved_girder and isinstance(self.bridge, BridgeConfig)
                and self.bridge.modal_basis != "frame" and self.track_alignment is not None):
            raise ValueError("curved_girder: a viaduct of per-span modal groups "
                             "(bridge.modal_basis='span') has straight spans only; set "
                             "curved_girder=False for a straight girder under the curve")

    @property
    def girder_bridge(self):
        """The bridge the passage couples to: ``bridge``, or, with ``curved_girder`` on a
        curved alignment, that ``BridgeConfig`` with the alignment's curvature over the
        bridge as its ``plan_curvature`` (its knots between the abutments, and the
        abutments)."""
        bridge, alignment = self.bridge, self.track_alignment
        if (not self.curved_girder or alignment is None
                or not isinstance(bridge, BridgeConfig) or bridge.plan_curvature):
            return bridge
        length = bridge.n_spans * bridge.span_length
        inner = [(float(x), float(k)) for x, k in zip(alignment.x, alignment.kappa,
                                                       strict=True) if 0.0 < x < length]
        knots = ((0.0, float(alignment.curvature(0.0))), *inner,
                 (length, float(alignment.curvature(length))))
        if not is_curved(knots):
            return bridge
        return replace(bridge, plan_curvature=knots)

    def alignment_range(self) -> tuple[float, float]:
        """The stretch of track [m] an alignment must cover: every body of the train from
        the start to the end of the passage, with 10 m to spare at either end."""
        bridge_length = self.bridge.n_spans * self.bridge.span_length
        span = self.axle_span()
        return -self.run_in - span - 10.0, bridge_length + span + self.run_out + 10.0

    @property
    def track_alignment(self) -> Alignment | None:
        """The alignment the passage runs on (``alignment``, or the one curve of
        ``curve_radius`` with its arc over the bridge and its transitions either side), or
        None on straight track."""
        if self.alignment is not None:
            return None if self.alignment.is_straight else self.alignment
        if math.isinf(self.curve_radius):
            return None
        lo, hi = self.alignment_range()
        bridge_length = self.bridge.n_spans * self.bridge.span_length
        return single_curve(self.curve_radius, 1e-3 * self.cant, self.transition, 0.0,
                            bridge_length, lo - 1.0, hi + 1.0)

    def _validate_short_waves(self) -> None:
        short = get_short_wave(self.short_wave)
        band = self.spectrum_band
        if short is not None and self.profile is not None:
            raise ValueError(f"short_wave {self.short_wave!r} adds a random short-wave sample "
                             f"to a spectral one; a measured profile carries its own short "
                             f"waves: use short_wave='none' with a profile")
        if short is not None and band[0] >= short.longest_wavelength:
            raise ValueError(f"short_wave {self.short_wave!r} adds wavelengths below "
                             f"{short.longest_wavelength:g} m, but band[0] = {band[0]:g} m;"
                             f" set band[0] below it, e.g. band=(0.1, {band[1]:g})")
        travel = self.speed * self.dt
        if band[0] < 2.0 * travel:
            raise ValueError(f"band[0] = {band[0]:g} m is shorter than two time steps of "
                             f"travel (2 v dt = {2 * travel:g} m); raise band[0] or reduce dt")

    @property
    def track_grid_step(self) -> float:
        """Spacing of the wheelset irregularity table [m]: TRACK_GRID_STEP, or finer so
        that the shortest wavelength band[0] spans TRACK_GRID_POINTS_PER_WAVELENGTH."""
        step = self.spectrum_band[0] / TRACK_GRID_POINTS_PER_WAVELENGTH
        # 0.3 / 6 rounds below 0.05: a relative tolerance keeps band[0] = 0.3 m on 0.05 m
        return TRACK_GRID_STEP if step >= TRACK_GRID_STEP * (1.0 - 1e-9) else step

    @property
    def profile(self) -> MeasuredProfile | None:
        """The measured profile, or None for a spectrum."""
        return self.irregularity if isinstance(self.irregularity, MeasuredProfile) else None

    @property
    def spectrum_band(self) -> tuple[float, float]:
        """The wavelength band of a spectral sample [m] (``band``, or 1-80 m)."""
        return DEFAULT_BAND if self.band is None else tuple(self.band)

    @property
    def irregularity_label(self) -> str:
        """The spectrum name, or the profile's file name."""
        return self.irregularity if self.profile is None else self.profile.name

    def axle_span(self) -> float:
        """Front to rear axle of the train [m]: ``n_cars - 1`` car lengths and the spread of
        one car's wheelset and motor interfaces (``CarModel.iface_offset``'s)."""
        veh = self.vehicle
        offsets = (*veh.axle_offsets(), *veh.bogie_offsets())
        return float((self.n_cars - 1) * veh.length + max(offsets) - min(offsets))

    def passage_distance(self) -> float:
        """Distance the front axle travels in the passage [m]: run-in, bridge, the train's
        axle span, run-out (until the last axle is ``run_out`` past the bridge)."""
        bridge_length = self.bridge.n_spans * self.bridge.span_length
        return self.run_in + bridge_length + self.axle_span() + self.run_out

    def n_steps(self) -> int:
        """Physics steps of the passage (``passage_steps`` of ``passage_distance``)."""
        return passage_steps(self.passage_distance(), self.speed, self.dt)

    def profile_range(self) -> tuple[float, float]:
        """The stretch of track [m] a measured profile must cover for this passage.

        From the front axle's start (x = -run_in; with ``taper`` = 0 the rear axle's, as
        the track is then not faded in) to the front axle's position at the last step,
        plus one cell of the solver's irregularity grid (``track_grid_step``) at either end.
        """
        x0 = -self.run_in
        lo = x0 if self.taper > 0.0 else x0 - self.axle_span() - self.track_grid_step
        hi = x0 + self.speed * self.dt * self.n_steps() + self.track_grid_step
        return lo, hi

    def _check_profile_coverage(self) -> None:
        lo, hi = self.profile_range()
        p = self.profile
        if p.x_start > lo or p.x_end < hi:
            bridge_length = self.bridge.n_spans * self.bridge.span_length
            raise ValueError(
                f"irregularity: {p._where()} covers x in [{p.x_start:g}, {p.x_end:g}] m, but "
                f"this passage needs [{math.floor(lo * 1e3) / 1e3:.3f}, "
                f"{math.ceil(hi * 1e3) / 1e3:.3f}] m (run-in {self.run_in:g} m, bridge "
                f"{bridge_length:g} m, train axles {self.axle_span():g} m, run-out "
                f"{self.run_out:g} m, x = 0 at the first abutment)")

    @property
    def lim(self):
        """The LIM model (the car's, so that static loads and forces agree)."""
        return self.vehicle.lim

    @property
    def speed(self) -> float:
        """Train speed [m/s]."""
        return self.speed_kmh / 3.6


# Every field's spec, in declaration order, and the check of each (the cross-field checks
# are ``Scenario.validate``'s)
FIELD_SPECS: dict[str, FieldSpec] = {f.name: replace(f.metadata["spec"], name=f.name)
                                     for f in fields(Scenario)}
FIELD_CHECKS: dict[str, Callable[[str, object], object]] = {
    name: spec.check for name, spec in FIELD_SPECS.items()}
