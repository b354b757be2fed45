"""The coupled train-bridge simulator: configuration, model, state and irregularity.

``BatchSimulator`` runs ``B`` passages over one bridge in lock-step (the vector
environment and the sweeps use it); ``Simulator`` is the single-passage front end with
``reset(seed)``, ``step(n_substeps, ...)`` and ``run()``.
"""

from __future__ import annotations

import dataclasses
import math
from collections import OrderedDict
from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from limenv.bridge.source import bridge_model
from limenv.compiled import FastCall, require_array
from limenv.sim import kernel
from limenv.sim.assembly import (
    Newmark,
    build_kernel_model,
    condense_car,
    initial_state,
    plate_table,
    workspace_for,
)
from limenv.sim.config import FIELD_SPECS, Scenario, passage_steps
from limenv.sim.contacts import contact_model
from limenv.sim.curve import CurveGrid, curve_table
from limenv.sim.indices import deck_cutoffs_hz
from limenv.sim.outputs import OutputSchema
from limenv.sim.results import PassageConstants, Results, StepView
from limenv.track import get_short_wave, make_irregularity

STATUS_TEXT = {
    kernel.STATUS_OK: "ok",
    kernel.STATUS_NONFINITE: "non-finite state",
    kernel.STATUS_COLLISION: "motor struck the reaction plate",
    kernel.STATUS_LIM_NOT_CONVERGED: "LIM force iteration did not converge",
    kernel.STATUS_CONTACT_NOT_CONVERGED: "wheel-rail contact iteration did not converge",
    kernel.STATUS_WINDOW: "the train reached a span beyond the viaduct's window (a faster "
                          "passage than the batch was built for)",
}


# Scenario fields every passage of a batch shares (the compiled arrays depend on them):
# those their spec marks shared, and the vehicle's LIM model ('lim' is Scenario.vehicle.lim)
SHARED_FIELDS = (*(name for name, spec in FIELD_SPECS.items() if spec.shared), "lim")


def _check_shared(scenario: Scenario, base: Scenario, label: str) -> None:
    for name in SHARED_FIELDS:
        if getattr(scenario, name) != getattr(base, name):
            raise ValueError(f"{label}.{name} differs from the batch's {name}; "
                             "every passage of a batch shares it")


def _check_grid(scenario: Scenario, grid_step: float, label: str) -> None:
    """The batch's irregularity table must resolve the scenario's shortest wavelength."""
    if scenario.track_grid_step < grid_step * (1.0 - 1e-12):
        raise ValueError(
            f"{label}.band[0] = {scenario.spectrum_band[0]:g} m needs an irregularity table step of "
            f"{scenario.track_grid_step:g} m, finer than this batch's {grid_step:g} m (made "
            "for a longer shortest wavelength); build it with the shortest band[0] it runs")


class SimulationError(RuntimeError):
    """A passage stopped on a physical failure or a numerical breakdown."""


@lru_cache(maxsize=8)
def _bridge(cfg):
    return bridge_model(cfg)


@lru_cache(maxsize=32)
def _car(contact: str, args: tuple, tilt_gravity: bool = True):
    """The car on the ``contact`` model, built from its ``car_args`` and ``tilt_gravity``
    (cached on them)."""
    return contact_model(contact).build_car(*args, tilt_gravity=tilt_gravity)


def _car_of(s: Scenario):
    """The car of a scenario on its contact (on creep contacts built for its speed and time
    step)."""
    return _car(s.contact, contact_model(s.contact).car_args(s), s.tilt_gravity)


@lru_cache(maxsize=8)
def _band_filtered(profile, band):
    return profile.band_filtered(band)


# The last irregularity tables drawn in this process (BatchSimulator.irregularity_table):
# key -> (read-only table, generator state after the draw).
_DRAWN: OrderedDict[tuple, tuple[np.ndarray, dict]] = OrderedDict()
CURVE_GRID_STEP = 0.1  # spacing of the curve tables' car-centre positions [m]
_MAX_DRAWN = 16  # about 1 MB each for the paper case's 0.1 m band


def _taper(x: np.ndarray, x_start: float, length: float) -> np.ndarray:
    """Raised-cosine fade-in window and its first two x-derivatives, shape (3, len(x))."""
    out = np.zeros((3, x.size))
    out[0] = 1.0
    if length <= 0.0:
        return out
    s = np.clip((x - x_start) / length, 0.0, 1.0)
    inside = (s > 0.0) & (s < 1.0)
    k = math.pi / length
    out[0] = np.where(s <= 0.0, 0.0, np.where(inside, 0.5 * (1 - np.cos(math.pi * s)), 1.0))
    out[1] = np.where(inside, 0.5 * k * np.sin(math.pi * s), 0.0)
    out[2] = np.where(inside, 0.5 * k * k * np.cos(math.pi * s), 0.0)
    return out


class BatchSimulator:
    """``B`` passages over one bridge stepped together by one compiled call.

    All scenarios share the bridge, the number of cars, the time step, the run-in and
    run-out lengths and the LIM model; speed, load case and irregularity may differ.
    """

    def __init__(self, scenarios: Sequence[Scenario], *, parallel: bool = False):
        scenarios = list(scenarios)
        if not scenarios:
            raise ValueError("scenarios must hold at least one Scenario")
        base = scenarios[0]
        for i, s in enumerate(scenarios):
            if not isinstance(s, Scenario):
                raise ValueError(f"scenarios[{i}] must be a Scenario, got {type(s).__name__}")
            _check_shared(s, base, f"scenarios[{i}]")
        self.scenarios = scenarios
        self.parallel = bool(parallel)
        self.bridge = _bridge(base.girder_bridge)
        self.contact = contact_model(base.contact)
        cars = [_car_of(s) for s in scenarios]
        self.car = cars[0]
        car_length = base.vehicle.length
        self.front_offset = float(np.max(self.car.iface_offset))  # front axle ahead of centre
        self.car_offsets = -self.front_offset - car_length * np.arange(base.n_cars)
        self.train_axle_span = base.axle_span()  # the car's interface offsets' spread
        self.passage_distance = base.passage_distance()  # run-in, run-out: shared
        self.x_front0 = -base.run_in
        # irregularity table spacing [m]: fine enough for every passage's band
        self.irr_dx = min(s.track_grid_step for s in scenarios)
        # the sampled track covers every axle from t = 0 to the end, plus one grid cell
        self.track_start = self.x_front0 - self.train_axle_span - 2 * self.irr_dx
        self.track_end = self.bridge.length + base.run_out + self.train_axle_span + 1.0
        self.n_grid = int(math.ceil((self.track_end - self.track_start) / self.irr_dx)) + 2
        zero_irr = np.zeros((self.n_grid, 3, 3))
        self.curve = self._curve_grid(base)
        self.shared, self.passages, self.kept_modes, contact_arrays = build_kernel_model(
            self.bridge, cars, [s.speed for s in scenarios], [self.x_front0] * len(scenarios),
            [zero_irr] * len(scenarios), [self.track_start] * len(scenarios), self.irr_dx,
            self.car_offsets, base.lim, base.dt, base.actuator_tau, contact=self.contact,
            lim_tol=base.lim_tol,
            plate_follows_track=base.plate_follows_track,
            curve=self.curve, vehicles=[s.vehicle for s in scenarios],
            tilt_gravity=base.tilt_gravity)
        self.n_motors = self.shared.motor_dofs.shape[0] * base.n_cars
        self.n_actuators = self.passages.B_act.shape[2] * base.n_cars
        self.contact_shared, self.contact_passages = contact_arrays
        self.schema = OutputSchema.of_model(
            self.shared, self.passages, base.n_cars, self.car.actuator_names,
            self.contact.wheel_contacts(self.contact_passages),
            self.contact.guided_wheelsets(self.contact_passages))
        self.layout = self.schema.layout
        self.state = initial_state(self.shared, self.passages, base.n_cars)
        self.ws = workspace_for(self.shared, self.passages, base.n_cars)
        B = len(scenarios)
        self.contact_state = self.contact.state(B, base.n_cars, self.contact_passages)
        self.contact_scratch = self.contact.scratch(B, base.n_cars, self.contact_passages)
        self.solver = kernel.SolverArgs(self.shared, self.passages, self.state, self.ws,
                                        self.layout, self.contact_shared, self.contact_passages,
                                        self.contact_state, self.contact_scratch)
        self._done = np.zeros(len(scenarios), dtype=np.int64)
        self._n_steps = np.zeros(len(scenarios), dtype=np.int64)
        self._zero_currents = np.ones((len(scenarios), self.n_motors))
        self._zero_act = np.zeros((len(scenarios), self.n_actuators))
        # the kernel's argument types are fixed here: skip their resolution at every call
        self._kernel = FastCall(kernel.step_batch_parallel if self.parallel
                                else kernel.step_batch)

    def _curve_grid(self, base: Scenario) -> CurveGrid | None:
        """The alignment on a grid of car-centre positions covering the passage
        (``CURVE_GRID_STEP``), or None on straight track."""
        alignment = base.track_alignment
        if alignment is None:
            return None
        x_lo = self.x_front0 + float(np.min(self.car_offsets)) - 1.0
        x_hi = self.x_front0 + self.passage_distance + float(np.max(self.car_offsets)) + 1.0
        n = int(math.ceil((x_hi - x_lo) / CURVE_GRID_STEP)) + 1
        return CurveGrid(alignment, x_lo, CURVE_GRID_STEP, n, float(base.creep.half_spacing),
                         float(base.hertz.wheel_radius))

    @property
    def size(self) -> int:
        return len(self.scenarios)

    @property
    def kept_mode_numbers(self) -> tuple[int, ...]:
        """The bridge modes the solver keeps (those with amplitude on the track line), by
        their number in the structure as ``limenv bridge`` prints it (1-based), ascending.
        ``kept_modes`` holds the same modes as 0-based indices in the solver's order."""
        return tuple(sorted(int(k) + 1 for k in self.kept_modes))

    def passage_constants(self, b: int = 0) -> PassageConstants:
        """What the indices of passage ``b``'s ``Results`` need from the models."""
        bridge = self.bridge
        section = bridge.section
        return PassageConstants(
            bridge_length=float(bridge.length), span_length=float(bridge.span_length),
            train_axle_span=self.train_axle_span,
            car_offsets=np.array(self.car_offsets, dtype=float),
            static_wheel_loads=self.passages.P_static[b].copy(),
            deck_cutoffs_hz=tuple(deck_cutoffs_hz(bridge).items()),
            kept_mode_numbers=self.kept_mode_numbers,
            track_eccentricity=float(bridge.track_eccentricity),
            rail_height=float(bridge.rail_height),
            shear_centre_height=(float(section.shear_centre_z) if section is not None
                                 else 0.5 * float(self.scenarios[b].bridge.section.height)),
            irregularity_x0=float(self.passages.irr_x0[b]),
            irregularity_dx=float(self.shared.irr_dx),
            irregularity=np.array(self.passages.irr[b, :, :, 0]),
            plate=np.array(self.passages.plate[b]))

    def results(self, rows: np.ndarray, b: int = 0, status: int | None = None) -> Results:
        """``Results`` of passage ``b`` from its output rows (its current status unless
        given)."""
        status = int(self.state.status[b]) if status is None else int(status)
        return Results(rows, self.schema, self.scenarios[b], status, self.passage_constants(b))

    def n_steps(self, b: int = 0) -> int:
        """Physics steps of the whole passage of simulation ``b``."""
        s = self.scenarios[b]
        return passage_steps(self.passage_distance, s.speed, s.dt)

    def irregularity_table(self, scenario: Scenario, rng: np.random.Generator) -> np.ndarray:
        """Wheelset irregularity table, faded in: a new sample drawn from ``rng``, or the
        scenario's measured profile (``rng`` unused); ``track_tables``' first table."""
        return self.track_tables(scenario, rng)[0]

    def track_tables(self, scenario: Scenario, rng: np.random.Generator
                     ) -> tuple[np.ndarray, np.ndarray]:
        """The wheelset irregularity table and the reaction plate's table
        (``limenv.sim.assembly.plate_table``), faded in.

        The plate lies on the sleepers and follows the track's geometry: a measured profile
        whole (it is the track's geometry as recorded), of a drawn sample the long-wave
        harmonics only (wavelengths from the short-wave spectrum's longest, 1 m, up): the
        short-wave component is the railhead's roughness, which the plate does not share.

        A drawn sample depends only on the state of ``rng``, the track and the train's
        geometry, not on the speed or the load case: the last tables drawn in this process
        are kept (``_DRAWN``, keyed by all of these) and a draw from the same state returns
        a copy of the kept one and leaves ``rng`` in the state the draw left it in, so the
        passages of one seed at every speed and load (``limenv paper``) draw it once."""
        motor = float(scenario.lim.motor_length)
        if scenario.irregularity == "none" and scenario.short_wave == "none":
            return np.zeros((self.n_grid, 3, 3)), np.zeros((self.n_grid, 5))
        if scenario.profile is not None:
            table = self._faded(scenario, self._profile_table(
                scenario, self._grid_x(), np.any(self._fade(scenario) != 0.0, axis=0)))
            return table, plate_table(table, self.irr_dx, motor)
        key = self._draw_key(scenario, rng)
        kept = _DRAWN.get(key)
        if kept is not None:
            _DRAWN.move_to_end(key)
            table, plate, state = kept
            rng.bit_generator.state = state
            return table.copy(), plate.copy()
        # the contact-patch filter belongs to the short-wave input (see docs/TRACK.md, Track input)
        patch = scenario.contact_patch_length if scenario.short_wave != "none" else 0.0
        sample = make_irregularity(scenario.irregularity, rng, self.track_start,
                                   self.track_end, band=scenario.spectrum_band,
                                   short_wave=scenario.short_wave, contact_patch_length=patch)
        half = self.car.contact_half_spacing
        table = self._faded(scenario, sample.wheelset_table(
            self.track_start, self.irr_dx, self.n_grid, half))
        short = get_short_wave(scenario.short_wave)
        if short is None:
            track = table
        else:
            keep = sample.wavenumbers <= 2.0 * math.pi / short.longest_wavelength * (1 + 1e-12)
            long_waves = dataclasses.replace(sample, harmonics=sample.harmonics[keep],
                                             coefficients=sample.coefficients[:, keep])
            track = self._faded(scenario, long_waves.wheelset_table(
                self.track_start, self.irr_dx, self.n_grid, half))
        plate = plate_table(track, self.irr_dx, motor)
        table.flags.writeable = False
        plate.flags.writeable = False
        _DRAWN[key] = (table, plate, rng.bit_generator.state)
        if len(_DRAWN) > _MAX_DRAWN:
            _DRAWN.popitem(last=False)
        return table.copy(), plate.copy()

    def _grid_x(self) -> np.ndarray:
        return self.track_start + self.irr_dx * np.arange(self.n_grid)

    def _fade(self, scenario: Scenario) -> np.ndarray:
        # zero behind the front axle's start: every axle starts on a perfect track
        return _taper(self._grid_x(), self.x_front0, scenario.taper)

    def _faded(self, scenario: Scenario, table: np.ndarray) -> np.ndarray:
        """``table`` (n_grid, wheelsets, value and two derivatives) faded in."""
        w = self._fade(scenario)
        out = np.empty_like(table)
        out[:, :, 0] = w[0, :, None] * table[:, :, 0]
        out[:, :, 1] = w[1, :, None] * table[:, :, 0] + w[0, :, None] * table[:, :, 1]
        out[:, :, 2] = (w[2, :, None] * table[:, :, 0] + 2 * w[1, :, None] * table[:, :, 1]
                        + w[0, :, None] * table[:, :, 2])
        return out

    def _draw_key(self, scenario: Scenario, rng: np.random.Generator) -> tuple:
        """Everything a drawn, faded table depends on."""
        patch = scenario.contact_patch_length if scenario.short_wave != "none" else 0.0
        return (type(rng.bit_generator).__name__, repr(rng.bit_generator.state),
                scenario.irregularity, tuple(scenario.spectrum_band), scenario.short_wave,
                float(patch), float(scenario.taper), float(self.track_start),
                float(self.track_end), float(self.irr_dx), int(self.n_grid),
                float(self.x_front0),
                np.asarray(self.car.contact_half_spacing, dtype=float).tobytes(),
                float(scenario.lim.motor_length))

    def _profile_table(self, scenario: Scenario, x: np.ndarray, used: np.ndarray) -> np.ndarray:
        """Table of the measured profile (band-filtered if ``scenario.band`` is set) at the
        grid points ``x`` that are ``used`` (not faded out) and inside the profile; the
        others are never read with a non-zero weight (``Scenario.profile_range``)."""
        profile = scenario.profile
        if scenario.band is not None:
            profile = _band_filtered(profile, tuple(scenario.band))
        inside = used & (x >= profile.x_start) & (x <= profile.x_end)
        table = np.zeros((self.n_grid, 3, 3))
        table[inside] = profile.wheelset_table_at(x[inside], self.car.contact_half_spacing)
        return table

    def reset(self, b: int, rng: np.random.Generator, scenario: Scenario | None = None) -> None:
        """Start passage ``b`` again (optionally with a new scenario), with a new
        irregularity sample from ``rng``."""
        if scenario is not None:
            _check_shared(scenario, self.scenarios[0], "scenario")
            _check_grid(scenario, self.irr_dx, "scenario")
            self.load_car(b, scenario)
        self.passages.irr[b], self.passages.plate[b] = self.track_tables(self.scenarios[b], rng)
        st = self.state
        for arr in (st.q, st.qd, st.qdd, st.u, st.ud, st.udd, st.f_act, st.lim_u,
                    st.win_lo, st.park_q, st.park_qd, st.park_t, *self.contact_state):
            arr[b] = 0.0
        st.t[b] = 0.0
        st.lim_w[b] = 0.0
        st.lim_w[b, ..., 0] = self.shared.lim_f0
        st.status[b] = kernel.STATUS_OK

    def load_car(self, b: int, scenario: Scenario) -> None:
        """Passage ``b`` takes ``scenario`` (already checked against the batch) with its
        car (vehicle, load case) and speed; the state and the irregularity stay."""
        self.scenarios[b] = scenario
        car = _car_of(scenario)
        fields = condense_car(car, Newmark(scenario.dt), scenario.speed, self.contact)
        for key, val in fields.pop("contact").items():
            getattr(self.contact_passages, key)[b] = val
        for key, val in fields.items():
            getattr(self.passages, key)[b] = val
        self.passages.speed[b] = scenario.speed
        if self.curve is not None:
            self.passages.curve[b] = curve_table(car, scenario.vehicle, self.curve,
                                                 scenario.speed, fields["Khat_inv"],
                                                 fields["Q"], self.shared.obs_rows)

    def step(self, n_substeps: int, currents: np.ndarray | None = None,
             actuator_force: np.ndarray | None = None,
             out: np.ndarray | None = None,
             n_steps: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Advance all passages by ``n_substeps`` physics steps with constant controls.

        currents: (B, n_motors) current factors I/I0 (1 = passive); actuator_force:
        (B, n_actuators) force commands [N] (0 = passive); n_steps: (B,) int64 steps of
        each passage, 0 to ``n_substeps`` (default: ``n_substeps`` for every passage; a
        passage given 0 stays where it is). Returns the per-step outputs (B, n_substeps,
        width; the rows past a passage's steps as ``out`` held them, else zero) and the
        steps actually taken per passage.
        """
        B = self.size
        currents = self._zero_currents if currents is None else np.ascontiguousarray(
            currents, dtype=float)
        actuator_force = self._zero_act if actuator_force is None else np.ascontiguousarray(
            actuator_force, dtype=float)
        if currents.shape != (B, self.n_motors):
            raise ValueError(f"currents must have shape {(B, self.n_motors)}, got {currents.shape}")
        if actuator_force.shape != (B, self.n_actuators):
            raise ValueError(f"actuator_force must have shape {(B, self.n_actuators)}, "
                             f"got {actuator_force.shape}")
        if n_steps is None:
            n_steps = self._n_steps
            n_steps[:] = n_substeps
        else:
            n_steps = require_array("n_steps", n_steps, np.int64, 1)
            if n_steps.shape != (B,) or n_steps.min() < 0 or n_steps.max() > n_substeps:
                raise ValueError(f"n_steps must hold {B} step counts in [0, {n_substeps}], "
                                 f"got {n_steps!r}")
        if (out is None or out.shape != (B, n_substeps, self.layout.width)
                or out.dtype != np.float64 or not out.flags.c_contiguous):
            out = np.zeros((B, n_substeps, self.layout.width))
        self._kernel(*self.solver, currents, actuator_force, n_steps, out, self._done)
        return out, self._done.copy()


class Simulator:
    """One passage of the train over the bridge.

    >>> sim = Simulator(Scenario(speed_kmh=70, load="AW2"))
    >>> results = sim.run(seed=1)        # doctest: +SKIP
    >>> results.paper_maxima()["deck_vertical_displacement_mm"]   # doctest: +SKIP
    """

    def __init__(self, scenario: Scenario | None = None):
        self.scenario = scenario if scenario is not None else Scenario()
        self.batch = BatchSimulator([self.scenario])
        self.rng = np.random.default_rng()

    @property
    def n_steps(self) -> int:
        return self.batch.n_steps(0)

    def reset(self, seed: int | None = None, *, rng: np.random.Generator | None = None,
              scenario: Scenario | None = None) -> None:
        """New passage: train at the start, bridge at rest, a new irregularity sample
        drawn from ``rng`` (or from ``numpy.random.default_rng(seed)``)."""
        if scenario is not None:
            self.scenario = scenario
        self.rng = rng if rng is not None else np.random.default_rng(seed)
        self.batch.reset(0, self.rng, scenario)

    def step(self, n_substeps: int = 1, currents=None, actuator_force=None) -> StepView:
        """Advance by ``n_substeps`` physics steps with constant controls.

        currents: (n_motors,) I/I0 per motor; actuator_force: (n_actuators,) [N].
        """
        cur = None if currents is None else np.asarray(currents, dtype=float)[None, :]
        act = None if actuator_force is None else np.asarray(actuator_force, dtype=float)[None]
        out, done = self.batch.step(n_substeps, cur, act)
        return StepView(out[0, : done[0]], self.batch.schema, int(self.batch.state.status[0]))

    def run(self, seed: int | None = None, *, rng: np.random.Generator | None = None,
            chunk: int = 2000) -> Results:
        """Reset and simulate the whole passage with zero control.

        Raises ``SimulationError`` on a physical failure (the results so far are kept in
        the exception's ``results`` attribute).
        """
        self.reset(seed, rng=rng)
        total = self.n_steps
        hist = np.zeros((total, self.batch.layout.width))
        pos = 0
        while pos < total:
            n = min(chunk, total - pos)
            view = self.step(n)
            hist[pos:pos + view.rows.shape[0]] = view.rows
            pos += view.rows.shape[0]
            if view.status != kernel.STATUS_OK:
                res = self.batch.results(hist[:pos], 0, view.status)
                err = SimulationError(f"passage stopped at t = {hist[pos - 1, 0]:.3f} s: "
                                      f"{STATUS_TEXT[view.status]}")
                err.results = res
                raise err
        return self.batch.results(hist, 0, kernel.STATUS_OK)

