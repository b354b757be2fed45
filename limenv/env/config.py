"""Keyword arguments of ``LimBridge-v0``: a ``Scenario`` and what only the environment has.

``EnvConfig`` holds the passage as a ``limenv.sim.Scenario`` (which checks its own fields)
and the environment's own settings: the speeds and load cases sampled at each reset, the
control mode, the observation, the reward weights and limits and the episode caps. The
environments take the scenario's fields as flat keyword arguments (``n_cars=2``,
``band=(0.1, 80)``, ``sim_dt=5e-4``; ``SCENARIO_KEYWORDS``), which
``EnvConfig.from_kwargs`` sorts into the two.
"""

from __future__ import annotations

import inspect
import typing
from dataclasses import dataclass, fields, replace

import numpy as np

from limenv import validation as v
from limenv.env.realism import check_interface, check_randomization
from limenv.sim.config import (
    FIELD_CHECKS,
    FIELD_SPECS,
    Scenario,
    check_load,
    check_speed_kmh,
)
from limenv.sim.presets import (  # noqa: F401  (ACTUATOR_TAU: the env's, re-exported)
    ACTUATOR_TAU,
    PRESETS,
    TRAINING_TASK,
    check_preset,
)
from limenv.vehicle import LOAD_CASES

CONTROL_MODES = ("suspension", "motor", "both")
OBSERVATION_MODES = ("sensors", "full")
MAX_SUBSTEPS = 10_000  # physics steps per control step (the step's row buffer holds them)
MAX_WEIGHT = 1e6  # reward weights above it could overflow a passage's return
CONTACT = TRAINING_TASK.contact  # the env's wheel-rail contact: its reward and costs use Q/P
# and dP/P, which the elastic contact bounds (the rigid contact of paper Eq. 12 lets dP/P
# follow the band edge) and the creep contact takes from the wheels' own forces (with
# 'hertz' and 'rigid' the lateral force is the primary springs' on a wheelset that follows
# the track)

DEFAULT_PRESET = "training_task"  # the passage of the default environment
DEFAULT_SCENARIO = PRESETS[DEFAULT_PRESET]

# Fields of the scenario the environment takes as its own keywords: sampled at each reset,
# ``speed_kmh`` from a range and ``load`` from a sequence (the scenario holds the lowest
# speed and the first load case)
SAMPLED_FIELDS = ("speed_kmh", "load")
# Keyword arguments of the environment that set a field of its scenario: keyword -> field,
# every field's keyword (``FieldSpec.env_keyword``) but the sampled ones. ``n_modes`` sets
# ``bridge.n_modes``.
SCENARIO_KEYWORDS = {spec.env_keyword: name for name, spec in FIELD_SPECS.items()
                     if name not in SAMPLED_FIELDS}


def _is_scalar(value) -> bool:
    """Not a sequence: a number (a 0-d array too) or anything else that is no range."""
    return not (isinstance(value, tuple | list)
                or (isinstance(value, np.ndarray) and value.ndim != 0))


def _cut_off(value) -> int | None:
    """``max_episode_steps``: None or -1 (gymnasium's "no limit") -> None, else >= 1."""
    if value is None:
        return None
    n = v.integer("max_episode_steps", value, -2**63)
    if n == -1:
        return None
    if n < 1:
        raise ValueError(f"max_episode_steps must be an integer >= 1, or None or -1 for no "
                         f"cut-off, got {value!r}")
    return n


def check_speed_range(name: str, value) -> tuple[float, float]:
    """A fixed speed or a (low, high) range [km/h] -> (low, high); each end a speed the
    scenario accepts (``check_speed_kmh``)."""
    if not _is_scalar(value):
        lo, hi = v.pair(name, value, "a speed in km/h or a (low, high) range")
        lo = check_speed_kmh(f"{name}[0]", lo)
        hi = check_speed_kmh(f"{name}[1]", hi)
        if hi < lo:
            raise ValueError(f"{name}[1] must be >= {name}[0] = {lo!r}, got {value!r}")
    else:
        try:
            lo = hi = check_speed_kmh(name, value)
        except v.ArgumentTypeError:
            raise v.ArgumentTypeError(f"{name} must be a speed in km/h or a (low, high) "
                                      f"range, got {value!r}") from None
    return lo, hi


def check_load_cases(name: str, value) -> tuple[str, ...]:
    """A load case or a sequence of load cases to sample from -> tuple of names."""
    if isinstance(value, str):
        cases = (value,)
    elif isinstance(value, tuple | list):
        cases = tuple(value)
    elif isinstance(value, np.ndarray) and value.ndim == 1:
        cases = tuple(value.tolist())
    else:
        raise v.ArgumentTypeError(f"{name} must be a load case of {LOAD_CASES} or a "
                                  f"sequence of them, got {value!r}")
    if not cases:
        raise ValueError(f"{name} must name at least one load case of {LOAD_CASES}")
    return tuple(check_load(name, c) for c in cases)


@dataclass(frozen=True)
class EnvConfig:
    """The configuration of ``LimBridgeEnv`` / ``LimBridgeVectorEnv``: the passage
    (``scenario``) and what only the environment has.

    ``speed_kmh`` is a speed or a (low, high) range sampled uniformly at each reset;
    ``load`` is a load case or a sequence of them sampled uniformly at each reset; None
    (either): the scenario's. The scenario then holds the lowest speed and the first load
    case (the passage of a reset without options, before any sampling). The environments
    take the scenario's fields as flat keyword arguments (``from_kwargs``). ``preset``
    names the scenario the passage starts from (``limenv.sim.presets.PRESETS``; default
    'training_task'); ``scenario`` None is the preset's.
    """

    preset: str = DEFAULT_PRESET  # the named scenario the passage starts from (PRESETS)
    control: str = "suspension"  # 'suspension', 'motor' or 'both'
    observation: str = "sensors"  # 'sensors' or 'full'
    ctrl_dt: float = 0.01  # control step [s]; ctrl_dt / scenario.dt an integer
    speed_kmh: float | tuple[float, float] | None = None  # speed [km/h] or sampled range
    load: str | tuple[str, ...] | None = None  # load case or cases sampled per episode
    scenario: Scenario | None = None  # the passage (None: the preset's): train, track,
    # bridge, time step
    max_vertical_force: float = 10.0e3  # vertical actuator force at |action| = 1 [N]
    max_lateral_force: float = 5.0e3  # lateral actuator force at |action| = 1 [N]
    current_delta: float = 0.2  # motor current factor I/I0 = 1 + current_delta * action [-]
    w_carbody_acc: float = 1.0  # weight of the car-body acceleration term
    w_gap: float = 0.5  # weight of the magnetic-gap deviation term
    w_qp: float = 0.5  # weight of the derailment-factor term
    w_effort: float = 0.1  # weight of the actuator-effort term
    w_failure: float | None = None  # weight per remaining step at failure; None: limit step cost
    qp_limit: float = 0.8  # derailment factor Q/P allowed (UIC 518, Nadal), cost threshold
    dpp_limit: float = 0.6  # offload factor dP/P allowed (GB 5599), cost threshold
    max_episode_steps: int | None = None  # own cut-off [control steps]; None or -1: none
    max_passage_steps: int = 1_000_000  # longest passage accepted [physics steps]
    # what the controller senses and commands (limenv.env.interface); every one off by default
    acc_noise_density: float = 0.0  # accelerometer noise density [m/s^2/sqrt(Hz)]
    rate_noise_density: float = 0.0  # gyroscope noise density [rad/s/sqrt(Hz)]
    displacement_noise_density: float = 0.0  # stroke and gap sensor noise density [m/sqrt(Hz)]
    sensor_bandwidth: float | None = None  # noise bandwidth [Hz]; None: 1 / (2 ctrl_dt)
    sensor_delay: int = 0  # age of the observation [control steps]
    force_rate_limit: float | None = None  # actuator force command rate limit [N/s]
    current_rate_limit: float | None = None  # motor current factor rate limit [1/s]
    preview_distance: float = 0.0  # track preview ahead of the front wheelset [m]; 0: none
    preview_spacing: float = 1.0  # spacing of the preview points [m]
    wheelbase_preview: bool = False  # the irregularity under every following wheelset
    # vehicle parameters drawn per episode (limenv.env.randomize); every one off by default
    payload_range: tuple[float, float] | None = None  # car-body payload, fraction AW0 -> AW2
    stiffness_tolerance: float = 0.0  # relative half-width of the suspension stiffness draws
    damping_tolerance: float = 0.0  # relative half-width of the suspension damping draws

    def __post_init__(self) -> None:
        # numpy scalars, lists -> plain values; the scenario (the preset's unless given) at
        # the lowest speed and the first load case
        object.__setattr__(self, "preset", check_preset("preset", self.preset))
        if self.scenario is None:
            object.__setattr__(self, "scenario", PRESETS[self.preset])
        for name, value in self._checked().items():
            object.__setattr__(self, name, value)
        lo, case = self.speed_range[0], self.load_cases[0]
        if (self.scenario.speed_kmh, self.scenario.load) != (lo, case):
            object.__setattr__(self, "scenario", replace(self.scenario, speed_kmh=lo,
                                                         load=case))

    @classmethod
    def from_kwargs(cls, kwargs: dict, others: tuple[str, ...] = ()) -> EnvConfig:
        """The configuration of an environment's flat keyword arguments (``KEYWORDS``: the
        fields of ``EnvConfig`` but ``scenario``, and ``SCENARIO_KEYWORDS`` and
        ``n_modes`` for the scenario's fields, checked by the scenario's own checks under
        the keyword's name; the scenario starts from the preset ``preset``, whose fields
        the given ones replace); an unknown keyword is a ``ValueError`` that names it and lists
        the accepted ones (``others``: the environment's own arguments, such as
        ``render_mode``). ``task`` names a task of ``limenv.env.tasks`` whose keywords
        the given ones replace."""
        from limenv.env.tasks import apply_task

        kwargs = apply_task(kwargs)
        unknown = [k for k in kwargs if k not in KEYWORDS]
        if unknown:
            raise ValueError(f"unknown keyword argument {', '.join(map(repr, unknown))}; "
                             f"accepted: {', '.join((*others, 'task', *KEYWORDS))}")
        own = {k: kwargs[k] for k in _OWN_FIELDS if k in kwargs}
        base = PRESETS[check_preset("preset", own.setdefault("preset", DEFAULT_PRESET))]
        passage = {name: FIELD_CHECKS[name](key, kwargs[key])
                   for key, name in SCENARIO_KEYWORDS.items() if key in kwargs}
        if kwargs.get("n_modes") is not None:
            bridge = passage.get("bridge", base.bridge)
            passage["bridge"] = replace(bridge, n_modes=kwargs["n_modes"])  # checks it
        if "speed_kmh" in own:
            passage["speed_kmh"] = check_speed_range("speed_kmh", own["speed_kmh"])[0]
        if "load" in own:
            passage["load"] = check_load_cases("load", own["load"])[0]
        bridge = passage.get("bridge", base.bridge)
        if getattr(bridge, "modal_basis", "frame") != "frame":
            raise ValueError("bridge: the environment couples the bridge frame's own modes "
                             "(modal_basis='frame'); the per-span modal groups of long "
                             f"viaducts (modal_basis={bridge.modal_basis!r}) run in "
                             "limenv.sim.Simulator")
        return cls(scenario=replace(base, **passage), **own)

    def keyword_arguments(self) -> dict:
        """The flat keyword arguments of this configuration (``KEYWORDS``, in that order):
        ``LimBridgeEnv(**config.keyword_arguments())`` has an equal configuration."""
        out = {}
        for f in fields(self):
            if f.name != "scenario":
                out[f.name] = getattr(self, f.name)
                continue
            for key, name in SCENARIO_KEYWORDS.items():
                if key == "bridge":
                    out["n_modes"] = None  # bridge.n_modes holds it
                out[key] = getattr(self.scenario, name)
        return out

    def validate(self) -> None:
        """Raise ``ValueError`` (``ArgumentTypeError`` for a wrong type) naming a bad field."""
        self._checked()
        self.scenario.validate()

    def _checked(self) -> dict:
        """Every checked field as the plain Python value it is kept as."""
        check_preset("preset", self.preset)
        if not isinstance(self.scenario, Scenario):
            raise v.ArgumentTypeError(f"scenario must be a Scenario, "
                                      f"got {type(self.scenario).__name__}")
        out = {"control": str(v.one_of("control", self.control, CONTROL_MODES)),
               "observation": str(v.one_of("observation", self.observation,
                                           OBSERVATION_MODES)),
               "ctrl_dt": v.positive("ctrl_dt", self.ctrl_dt)}
        dt = self.scenario.dt
        ratio = out["ctrl_dt"] / dt
        if ratio < 0.5 or abs(ratio - round(ratio)) > 1e-9 * ratio or ratio > MAX_SUBSTEPS:
            raise ValueError(f"ctrl_dt / sim_dt must be an integer in [1, {MAX_SUBSTEPS}], "
                             f"got {self.ctrl_dt!r} / {dt!r} = {ratio!r}")
        speed = self.scenario.speed_kmh if self.speed_kmh is None else self.speed_kmh
        lo, hi = check_speed_range("speed_kmh", speed)
        out["speed_kmh"] = lo if _is_scalar(speed) else (lo, hi)
        load = self.scenario.load if self.load is None else self.load
        cases = check_load_cases("load", load)
        out["load"] = cases[0] if isinstance(load, str) else cases
        for name in ("max_vertical_force", "max_lateral_force", "qp_limit", "dpp_limit"):
            out[name] = v.positive(name, getattr(self, name))
        out["current_delta"] = v.in_range("current_delta", self.current_delta, 0.0, 1.0,
                                          lo_open=True, hi_open=True)
        for name in ("w_carbody_acc", "w_gap", "w_qp", "w_effort"):
            out[name] = v.in_range(name, getattr(self, name), 0.0, MAX_WEIGHT)
        out["w_failure"] = (None if self.w_failure is None
                            else v.in_range("w_failure", self.w_failure, 0.0, MAX_WEIGHT))
        out["max_episode_steps"] = _cut_off(self.max_episode_steps)
        out["max_passage_steps"] = v.integer("max_passage_steps", self.max_passage_steps, 1)
        out.update(check_interface(self, out))
        out.update(check_randomization(self, out))
        return out

    @property
    def substeps(self) -> int:
        """Physics steps per control step."""
        return int(round(self.ctrl_dt / self.scenario.dt))

    @property
    def speed_range(self) -> tuple[float, float]:
        """(low, high) train speed [km/h]; equal ends for a fixed speed."""
        return check_speed_range("speed_kmh", self.speed_kmh)

    @property
    def load_cases(self) -> tuple[str, ...]:
        return check_load_cases("load", self.load)

    @property
    def controls_suspension(self) -> bool:
        return self.control in ("suspension", "both")

    @property
    def controls_motors(self) -> bool:
        return self.control in ("motor", "both")


_OWN_FIELDS = tuple(f.name for f in fields(EnvConfig) if f.name != "scenario")
# Every keyword argument of the environments, in the order their signature shows them
KEYWORDS = tuple(EnvConfig().keyword_arguments())


class _Shown:
    """A default that a signature shows by how it is made (``BridgeConfig()``)."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _keyword_parameters() -> dict[str, inspect.Parameter]:
    """Every keyword argument of the environments as a keyword-only parameter with its
    default and type."""
    hints = {**typing.get_type_hints(Scenario), **typing.get_type_hints(EnvConfig),
             "n_modes": int | None}
    hints.update({key: hints[name] for key, name in SCENARIO_KEYWORDS.items()})
    hints.update(speed_kmh=float | tuple[float, float], load=str | tuple[str, ...])
    params = {}
    for name, default in EnvConfig().keyword_arguments().items():
        if hasattr(default, "__dataclass_fields__"):
            default = _Shown(f"{type(default).__name__}()")
        params[name] = inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY,
                                         default=default, annotation=hints[name])
    return params


def config_signature(*leading: inspect.Parameter) -> inspect.Signature:
    """``self``, the ``leading`` parameters, then every keyword argument (``KEYWORDS``) as a
    keyword-only parameter with its default: what ``help()`` and ``inspect.signature``
    show for an environment that takes them as ``**kwargs``."""
    params = [inspect.Parameter("self", inspect.Parameter.POSITIONAL_OR_KEYWORD), *leading]
    return inspect.Signature([*params, *_keyword_parameters().values()])
