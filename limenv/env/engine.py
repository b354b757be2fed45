"""A batch of passages behind the single and the vector environment.

Both environments run the same code on a ``BatchSimulator`` (one passage for
``LimBridgeEnv``), so the vector environment reproduces single environments exactly.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from gymnasium.error import ResetNeeded as GymResetNeeded

from limenv import validation as v
from limenv.compiled import FastCall, require_array
from limenv.env._kernels import (
    FIELDS,
    EnvParams,
    EpisodeState,
    StepOutput,
    begin_step,
    end_step,
    observe_passages,
    step_passages,
)
from limenv.env.config import EnvConfig, check_load_cases, check_speed_range
from limenv.env.interface import ControlInterface
from limenv.env.observation import OBS_BOUND, ObservationMap
from limenv.env.randomize import VehicleRandomizer
from limenv.env.reward import DPP_FAILURE, TERM_CAP, TERMS, StepEvaluator, limit_step_cost
from limenv.env.trace import make_trace
from limenv.sim import BatchSimulator, SolverHandle
from limenv.sim.config import check_band, passage_steps
from limenv.sim.handle import STATUS_OK
from limenv.track.source import resolve_irregularity

RESET_OPTIONS = ("speed_kmh", "load", "irregularity", "band")


class ResetNeeded(GymResetNeeded, RuntimeError):
    """A step or render that needs a ``reset`` first (before the first one, or after the
    end of an episode): gymnasium's ``ResetNeeded`` (what ``OrderEnforcing``, and so the
    envs of ``gym.make`` and gymnasium's vector envs, raise), also a ``RuntimeError``."""


STEP_BEFORE_RESET = "Cannot call env.step() before calling env.reset()"


def check_options(options, *, reset_mask: bool) -> dict:
    """Validated reset options (``speed_kmh``, ``load``, ``irregularity``, ``band``);
    ``reset_mask`` (the vector environment's, checked there) is refused unless allowed."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise v.ArgumentTypeError(f"options must be a dict, got {type(options).__name__}")
    out = {}
    for key, value in options.items():
        if key == "reset_mask":
            if not reset_mask:
                raise ValueError("options['reset_mask'] is an option of the vector "
                                 "environment (autoreset_mode=DISABLED); a single "
                                 "environment resets as a whole")
            continue
        if key not in RESET_OPTIONS:
            raise ValueError(f"options[{key!r}] is not a reset option; accepted: "
                             f"{', '.join(RESET_OPTIONS)}")
        out[key] = value
    if "speed_kmh" in out:
        out["speed_kmh"] = check_speed_range("options['speed_kmh']", out["speed_kmh"])
    if "load" in out:
        out["load"] = check_load_cases("options['load']", out["load"])
    if "irregularity" in out:
        out["irregularity"] = resolve_irregularity("options['irregularity']",
                                                   out["irregularity"])
    if "band" in out:
        out["band"] = check_band("options['band']", out["band"])
    return out


class PassageBatch:
    """``B`` passages stepped together: controls, partial final steps, observations,
    reward terms and signals as arrays over the batch.

    The solver is reached through its ``limenv.sim.SolverHandle`` (``solver``); the
    episodes' mutable state is one ``EpisodeState`` (``episode``), the only owner of its
    arrays; ``interface`` is the ``ControlInterface`` of the passages."""

    def __init__(self, cfg: EnvConfig, n: int, parallel: bool = False):
        self.cfg = cfg
        self.base = cfg.scenario
        if cfg.speed_range[1] != cfg.speed_range[0]:  # a profile covers the fastest passage
            replace(cfg.scenario, speed_kmh=cfg.speed_range[1])
        self._distance = self.base.passage_distance()
        # before the cars are built: on creep contacts they are built for the speed
        self.check_passage(cfg.speed_range[0], "speed_kmh")
        self.sim = BatchSimulator([self.base] * n, parallel=parallel)
        self.solver = SolverHandle(self.sim)
        self.size = n
        self.substeps = cfg.substeps
        sim, solver = self.sim, self.solver
        names = sim.car.actuator_names
        per_car = np.array([cfg.max_lateral_force if "lateral" in nm else cfg.max_vertical_force
                            for nm in names])
        self.act_limits = np.tile(per_car, self.base.n_cars)
        self.n_susp = sim.n_actuators if cfg.controls_suspension else 0
        self.n_motor = sim.n_motors if cfg.controls_motors else 0
        self.n_action = self.n_susp + self.n_motor
        self.obs_map = ObservationMap(sim, solver, cfg, self.act_limits)
        self._current_delta = float(cfg.current_delta)
        self.evaluator = StepEvaluator(sim.schema, solver, cfg)
        self.weights = {"carbody_acc": cfg.w_carbody_acc, "gap": cfg.w_gap, "qp": cfg.w_qp,
                        "effort": cfg.w_effort,
                        "failure": (limit_step_cost({"carbody_acc": cfg.w_carbody_acc,
                                                     "gap": cfg.w_gap, "qp": cfg.w_qp,
                                                     "effort": cfg.w_effort})
                                    if cfg.w_failure is None else cfg.w_failure)}
        self._weight_array = np.array([self.weights[k] for k in TERMS])
        self._max_steps = -1 if cfg.max_episode_steps is None else int(cfg.max_episode_steps)
        # one compiled step; with ``parallel`` three calls, the solver's multi-core step
        # between the actions and the evaluation (a compiled function calling a parallel
        # one cannot be cached)
        self.parallel = bool(parallel)
        # typed at their first calls: per batch, whose solver tuples depend on the contact
        self._step_passages = FastCall(step_passages)
        self._observe_passages = FastCall(observe_passages)
        if self.parallel:
            self._begin, self._end = FastCall(begin_step), FastCall(end_step)
        om, ev = self.obs_map, self.evaluator
        schema = sim.schema
        # what the compiled step only reads, made once
        self.params = EnvParams(
            act_limits=np.ascontiguousarray(self.act_limits, dtype=float),
            current_delta=self._current_delta, n_susp=int(self.n_susp),
            n_motor=int(self.n_motor), substeps=int(self.substeps), max_steps=self._max_steps,
            weights=self._weight_array, eval_cols=ev.columns, eval_ref=ev.ref,
            term_cap=float(TERM_CAP), dpp_failure=float(DPP_FAILURE),
            obs_block=np.ascontiguousarray(om.block, dtype=np.int64),
            obs_pos=np.ascontiguousarray(om.pos, dtype=np.int64), obs_offset=om.offset,
            obs_scale=om.scale, obs_bound=float(OBS_BOUND), t_col=schema.column("t"),
            x_col=schema.column("x_front"))
        # the row a reset leaves: train at its start, every gap at the design gap
        self.reset_row = np.zeros(schema.width)
        for name in ("gap", "gap_min"):
            schema.view(self.reset_row[None], name)[:] = solver.design_gap
        self.reset_row[schema.column("x_front")] = solver.start_position
        self.randomizer = VehicleRandomizer(cfg)
        self.interface = ControlInterface(cfg, self)
        self.episode = self._new_episodes()

    def _new_episodes(self) -> EpisodeState:
        """The state of ``size`` passages before their first reset."""
        n, sim, face = self.size, self.sim, self.interface
        n_base = self.obs_map.size
        return EpisodeState(
            currents=np.ones((n, sim.n_motors)), forces=np.zeros((n, sim.n_actuators)),
            n_steps=np.zeros(n, dtype=np.int64),
            step_rows=np.zeros((n, self.substeps, sim.schema.width)),
            done=np.ones(n, dtype=np.int64), taken=np.zeros(n, dtype=np.int64),
            steps=np.zeros(n, dtype=np.int64),
            n_phys=np.array([sim.n_steps(b) for b in range(n)], dtype=np.int64),
            last_row=np.tile(self.reset_row, (n, 1)),
            trace=make_trace(0, 0, 1, n_base, self.n_action, sim.schema.width),
            speed_kmh=np.full(n, self.base.speed_kmh),
            needs_reset=np.ones(n, dtype=bool), never_reset=np.ones(n, dtype=bool),
            observation=np.zeros((n, face.size), dtype=np.float32),
            command=np.zeros((n, self.n_action)), pending=np.zeros((n, self.n_action)),
            rate_limited=np.zeros(n, dtype=bool),
            readings=np.zeros((n, face.sensors.delay + 1, n_base), dtype=np.float32),
            reading_head=np.zeros(1, dtype=np.int64))

    @property
    def scenarios(self) -> list:
        """The scenario of each passage's episode (the batch's own list, read-only here)."""
        return self.sim.scenarios

    @property
    def trace(self):
        """The running trace's buffers (``limenv.env.trace.Trace``; capacity 0: none)."""
        return self.episode.trace

    def start_trace(self, capacity: int, stride: int, n_obs: int | None = None):
        """Trace buffers (``limenv.env.trace``) that the one-call step fills with passage
        0's steps from now on (one trace at a time): ``capacity`` control steps and room
        for their solver rows of every ``stride``-th physics step (observations of
        ``n_obs`` entries, default the base observation's; the step writes those)."""
        rows = capacity * -(-self.substeps // stride)  # at most that many rows a step
        n_obs = self.obs_map.size if n_obs is None else n_obs
        trace = make_trace(capacity, rows, stride, n_obs, self.n_action, self.sim.schema.width)
        self.episode = self.episode._replace(trace=trace)
        return trace

    @property
    def tracing(self) -> bool:
        return self.trace.reward.shape[0] > 0

    def stop_trace(self, trace=None) -> None:
        """End the trace (only if it is ``trace``, when given)."""
        if trace is None or trace is self.trace:
            self.episode = self.episode._replace(trace=make_trace(
                0, 0, 1, self.obs_map.size, self.n_action, self.sim.schema.width))

    # -- episodes ------------------------------------------------------------------

    @property
    def passage_distance(self) -> float:
        """Distance the front axle travels in a passage [m]: run-in, bridge, train, run-out."""
        return self._distance

    def passage_steps(self, speed_kmh: float) -> int:
        """Physics steps of a passage at ``speed_kmh`` (``BatchSimulator.n_steps``)."""
        return passage_steps(self.passage_distance, speed_kmh / 3.6, self.base.dt)

    def check_passage(self, speed_kmh: float, name: str) -> None:
        """Refuse a passage at ``speed_kmh`` (the value of argument ``name``) of more than
        ``max_passage_steps`` physics steps."""
        distance, dt = self.passage_distance, self.base.dt
        speed = speed_kmh / 3.6  # 0 for the smallest subnormal speeds
        steps = distance / speed / dt if speed > 0.0 else math.inf
        cap = self.cfg.max_passage_steps
        if not steps <= cap + 1e-9:
            slowest = 3.6 * distance / (cap * dt)
            raise ValueError(
                f"{name} = {speed_kmh:g} km/h makes a passage of {steps:.4g} physics steps "
                f"({distance:.1f} m at sim_dt = {dt:g} s), more than max_passage_steps = "
                f"{cap}: give a speed >= {slowest:.4g} km/h or raise max_passage_steps")

    def check_options(self, options, *, reset_mask: bool) -> dict:
        """``check_options``, and the passage of the options' lowest speed."""
        opts = check_options(options, reset_mask=reset_mask)
        if "speed_kmh" in opts:
            self.check_passage(opts["speed_kmh"][0], "options['speed_kmh']")
        if "load" in opts:
            self.randomizer.check_load(opts["load"], "options['load']")
        if opts.get("band") is not None:
            self._check_band(opts["band"])
        return opts

    def _check_band(self, band: tuple[float, float]) -> None:
        """A reset's band must be one the batch's irregularity table (made for the
        environment's own band) resolves."""
        try:
            step = replace(self.base, band=band).track_grid_step
        except ValueError as exc:  # the scenario's checks of a band
            raise ValueError(f"options['band']: {exc}") from None
        table = self.solver.irregularity_step
        if step < table * (1.0 - 1e-12):
            raise ValueError(
                f"options['band'] = ({band[0]:g}, {band[1]:g}) needs an irregularity table "
                f"step of {step:g} m, finer than this environment's {table:g} m (made for "
                f"band[0] = {self.base.spectrum_band[0]:g} m); make the environment with "
                f"band=({band[0]:g}, {band[1]:g}), or a shorter band[0], to reset with it")

    def longest_episode(self) -> int:
        """Control steps of the slowest passage of the configuration."""
        steps = math.ceil(self.passage_steps(self.cfg.speed_range[0]) / self.substeps)
        cap = self.cfg.max_episode_steps
        return steps if cap is None else min(steps, cap)

    def draw_scenario(self, rng: np.random.Generator, options: dict):
        lo, hi = options.get("speed_kmh", self.cfg.speed_range)
        speed = lo if lo == hi else float(rng.uniform(lo, hi))
        cases = options.get("load", self.cfg.load_cases)
        load = cases[0] if len(cases) == 1 else cases[int(rng.integers(len(cases)))]
        return replace(self.base, speed_kmh=speed, load=load,
                       irregularity=options.get("irregularity", self.base.irregularity),
                       band=options.get("band", self.base.band))

    def reset(self, b: int, rng: np.random.Generator, options: dict) -> None:
        """New episode of passage ``b``: scenario and irregularity drawn from ``rng``."""
        scenario = self.draw_scenario(rng, options)
        old = self.sim.scenarios[b]
        same = (old.speed_kmh, old.load, old.irregularity, old.band) == (
            scenario.speed_kmh, scenario.load, scenario.irregularity, scenario.band)
        self.sim.reset(b, rng, None if same else scenario)
        if self.randomizer.active:
            self.randomizer.apply(self.solver, b, scenario, rng)
        ep = self.episode
        ep.speed_kmh[b] = self.scenarios[b].speed_kmh
        ep.n_phys[b] = self.sim.n_steps(b)
        ep.taken[b] = 0
        ep.steps[b] = 0
        ep.currents[b] = 1.0
        ep.forces[b] = 0.0
        ep.last_row[b] = self.reset_row
        ep.needs_reset[b] = False
        ep.never_reset[b] = False

    # -- stepping ------------------------------------------------------------------

    def observe(self) -> np.ndarray:
        """(B, n_obs) float32 observations of the current state (after a reset; a step
        returns its own)."""
        out = np.empty((self.size, self.obs_map.size), dtype=np.float32)
        self._observe_passages(self.solver.tuples, self.params, self.episode, out)
        return out

    def info_arrays(self, out: np.ndarray, status: np.ndarray, clipped: np.ndarray) -> dict:
        """The evaluation output as named arrays, with the integer status and clipped
        counts and the speed."""
        ev = {k: out[:, i] for i, k in enumerate(FIELDS)}
        ev["status"] = status
        ev["action_clipped"] = clipped
        ev["speed_kmh"] = self.episode.speed_kmh.copy()
        return ev

    def step(self, actions: np.ndarray):
        """One control step with ``actions`` (B, n_action), a float64 C array of the caller's
        own (``TypeError`` for another dtype or a non-contiguous array): clipped to [-1, 1]
        in place and applied (``ValueError`` for a NaN or infinite entry, before anything
        changes), the physics steps, the evaluation and the observation, all in one
        compiled call (``step_passages``), which also fills the trace (``start_trace``). A
        passage takes ``substeps`` physics steps, fewer in its last control step (the
        solver's per-passage step count; the others go on), and ``substeps`` again past its
        end (awaiting a reset). Returns
        reward, evaluation output, status, terminated, truncated, the observations and the
        clipped entries per passage."""
        require_array("actions", actions, np.float64, 2)
        if actions.shape != (self.size, self.n_action):
            raise ValueError(f"actions must have shape {(self.size, self.n_action)}, "
                             f"got {actions.shape}")
        R = self.substeps
        ep = self.episode
        n_steps = ep.n_steps
        np.subtract(ep.n_phys, ep.taken, out=n_steps)
        n_steps[(n_steps < 1) | (n_steps > R)] = R
        B = self.size
        res = StepOutput(ev=np.zeros((B, len(FIELDS))), status_code=np.empty(B, dtype=np.int64),
                         reward=np.empty(B), terminated=np.empty(B, dtype=bool),
                         truncated=np.empty(B, dtype=bool),
                         obs=np.empty((B, self.obs_map.size), dtype=np.float32),
                         clipped=np.empty(B, dtype=np.int64))
        if self.parallel:
            failed = self._begin(self.params, ep, actions, res)
            if not failed:
                self.solver.advance_parallel(ep.currents, ep.forces, ep.n_steps, ep.step_rows,
                                             ep.done)
                self._end(self.solver.tuples, self.params, ep, actions, res)
        else:
            failed = self._step_passages(self.solver.tuples, self.params, ep, actions, res)
        if failed:
            raise ValueError(f"action must be finite, got {actions!r}")
        return (res.reward, res.ev, res.status_code, res.terminated, res.truncated, res.obs,
                res.clipped)

    def last_outputs(self, b: int) -> np.ndarray:
        """Solver output rows of passage ``b``'s last step (a copy)."""
        ep = self.episode
        return ep.step_rows[b, :ep.done[b]].copy()

    def reset_info(self, b: int) -> dict:
        return {"t": 0.0, "x_front": self.solver.start_position,
                "speed_kmh": float(self.scenarios[b].speed_kmh), "status": STATUS_OK}
