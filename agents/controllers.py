"""Classical controllers of LimBridge-v0 behind the stable-baselines3 ``predict`` interface.

Every controller is built from an environment (single, native vector or SB3 adapter) and
reads the observation entries it needs by their labels (``observation_labels``), so it
works for any number of cars and any control mode that has its actuators:

>>> env = gym.make("LimBridge-v0", n_cars=1)                         # doctest: +SKIP
>>> ctrl = Skyhook.for_env(env)                                        # doctest: +SKIP
>>> obs, _ = env.reset(seed=0); state = None; start = True             # doctest: +SKIP
>>> action, state = ctrl.predict(obs, state, start)                    # doctest: +SKIP

``predict(observation, state=None, episode_start=None, deterministic=True)`` takes one
observation ``(m,)`` or a batch ``(n, m)`` and returns the action(s) and the controller's
filter state, which the caller passes back at the next step, as for SB3 recurrent
policies (``evaluate_policy`` does this). ``episode_start`` (bool per row) clears the
filter state of new episodes; ``state=None`` starts from rest.
"""

from __future__ import annotations

import math

import numpy as np

from agents.curving import QuasiStaticLateral, body_sensor_offsets
from limenv.env.observation import ACC_CARBODY, GAP, RATE_CARBODY

# Gains chosen by agents/tune.py on the default physics (agents/README.md "Gain
# searches"), per actuator: the highest-return ones that keep a gain margin of 1.25 (the
# vertical loop goes unstable near 335e3, the lateral one near 700e3).
SKYHOOK_VERTICAL_GAIN = 240.0e3  # c_sky vertical [N s/m]
SKYHOOK_LATERAL_GAIN = 480.0e3  # c_sky lateral [N s/m]
ESTIMATOR_CORNER_HZ = 0.2  # leaky-integrator corner: integrates above it, forgets drift [Hz]
GAP_KP = 0.0  # gap controller: current-factor change per metre of gap deviation [1/m]
# (the search's best: any proportional gain lowers the return, the comfort costs more
# than the gap it holds)
GAP_KD = 2.0  # gap controller: current-factor change per m/s of gap rate [s/m]
GAP_RATE_CORNER_HZ = 15.0  # low-pass corner of the gap-rate estimate [Hz]
# Gains chosen per task (limenv.env.tasks) by ``python -m agents.tune --task NAME`` under
# the benchmark's admissibility rule (agents/README.md "Tasks"): task -> controller ->
# keyword arguments of its ``for_env``; a controller not listed keeps its defaults.
TASK_GAINS = {
    "nominal": {"skyhook": {"c_vertical": 330.0e3, "c_lateral": 640.0e3},
                "gap_pd": {"kp": 0.0, "kd": 2.0}},
    # the one-step sensor delay puts the skyhook's stability limit near 150 kN s/m and
    # makes every gap PD gain lose to passive on some passage
    "service": {"skyhook": {"c_vertical": 30.0e3, "c_lateral": 20.0e3},
                "gap_pd": {"kp": 0.0, "kd": 0.0}},
}
# the curve task has the service task's sensors, delay and actuators; its skyhook searched
# on the curve (``python -m agents.tune --task curve``, the table in
# agents/benchmark/round2/curve/skyhook_search.csv): every lateral skyhook gain loses to
# passive on all six admissibility passages, a vertical one above 15 kN s/m on two, and the
# curving force is admissible up to 200 kN m (best 150 kN m: 0.5 kN on each bogie at 300 m)
TASK_GAINS["curve"] = {"skyhook": {"c_vertical": 15.0e3, "c_lateral": 0.0,
                                   "curving_gain": 150.0e3},
                       "gap_pd": dict(TASK_GAINS["service"]["gap_pd"])}


def task_gains(task: str | None, name: str) -> dict:
    """The gains of controller ``name`` on the task ``task`` (None: the defaults)."""
    return dict(TASK_GAINS.get(task, {}).get(name, {})) if task is not None else {}


def _env_parts(env):
    """(config, observation labels) of a gymnasium env, native vector env or SB3 adapter."""
    base = getattr(env, "unwrapped", env)
    base = getattr(base, "venv", base)  # SB3 adapter -> native vector env
    while not hasattr(base, "observation_labels") and hasattr(base, "venv"):
        base = base.venv  # SB3 VecEnv wrappers
    if not hasattr(base, "observation_labels"):
        raise ValueError("env must be a LimBridge-v0 environment (single, vector or SB3)")
    return base.config, tuple(base.observation_labels)


def _n_action(env) -> int:
    """Actions per environment (single env, native vector env or SB3 adapter)."""
    return getattr(env, "single_action_space", env.action_space).shape[0]


def _index(labels: tuple[str, ...], label: str) -> int:
    try:
        return labels.index(label)
    except ValueError:
        raise ValueError(f"the observation has no entry {label!r}") from None


def _batch(observation) -> tuple[np.ndarray, bool]:
    obs = np.asarray(observation, dtype=np.float64)
    single = obs.ndim == 1
    return (obs[None, :] if single else obs), single


def _start_state(state, episode_start, n: int, width: int) -> np.ndarray:
    """The filter state (n, width): zeros for ``None`` and for rows starting an episode."""
    s = np.zeros((n, width)) if state is None else np.array(state, dtype=np.float64)
    s = s.reshape(n, width)
    if episode_start is not None:
        s[np.asarray(episode_start, dtype=bool).reshape(n)] = 0.0
    return s


class Controller:
    """Base of the classical controllers: the SB3 ``predict`` contract on batches."""

    n_action: int
    state_width: int = 0

    def step(self, obs: np.ndarray, state: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(n, m) observations and (n, state_width) state -> actions (n, n_action), state."""
        raise NotImplementedError

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        obs, single = _batch(observation)
        s = _start_state(state, episode_start, obs.shape[0], self.state_width)
        action, s = self.step(obs, s)
        action = np.clip(action, -1.0, 1.0).astype(np.float32)
        if single:
            return action[0], s[0]
        return action, s


class Passive(Controller):
    """Zero action: the passive train (the solver without control, bit for bit)."""

    def __init__(self, n_action: int):
        self.n_action = int(n_action)

    @classmethod
    def for_env(cls, env) -> Passive:
        return cls(_n_action(env))

    def step(self, obs, state):
        return np.zeros((obs.shape[0], self.n_action)), state


class VelocityEstimator:
    """Car-body absolute velocities from the observed accelerations by leaky integration.

    ``v_k = alpha v_(k-1) + dt a_k`` with ``alpha = exp(-2 pi f_c dt)``: an integrator
    above the corner ``f_c`` (phase error atan(f_c / f), 11 deg at the 1 Hz body modes for
    0.2 Hz) whose gain stays bounded below it, so offsets and drift do not accumulate.
    Per car: vertical above the front, rear bogie; lateral (CG height) above the front,
    rear bogie [m/s]. With ``curve`` (``agents.curving.QuasiStaticLateral`` at the lateral
    sensors, (front, rear) per car) the curve's quasi-static lateral acceleration is taken
    off the lateral readings first.
    """

    def __init__(self, labels: tuple[str, ...], n_cars: int, dt: float,
                 corner_hz: float = ESTIMATOR_CORNER_HZ,
                 curve: QuasiStaticLateral | None = None):
        names = ("body vertical acc front", "body vertical acc rear",
                 "body lateral acc front", "body lateral acc rear")
        self.index = np.array([_index(labels, f"car {c} {n}") for c in range(n_cars)
                               for n in names])
        self.dt = float(dt)
        self.alpha = math.exp(-2.0 * math.pi * corner_hz * dt)
        self.width = self.index.size
        if curve is not None and curve.offsets.size != 2 * n_cars:
            raise ValueError(f"curve must hold 2 sensor stations per car ({2 * n_cars}), got "
                             f"{curve.offsets.size}")
        self.curve = curve
        self.lateral = np.array([4 * c + 2 + j for c in range(n_cars) for j in range(2)])

    def update(self, obs: np.ndarray, velocity: np.ndarray) -> np.ndarray:
        """New velocity estimates (n, width) [m/s] from observations (n, m)."""
        acc = obs[:, self.index] * ACC_CARBODY
        if self.curve is not None:
            acc[:, self.lateral] -= self.curve.acceleration(obs)
        return self.alpha * velocity + self.dt * acc


class Skyhook(Controller):
    """Skyhook damping by the active secondary actuators.

    Each actuator pushes against the absolute velocity of the car body at its attachment
    point, ``F = -c_sky v`` (saturated at the force limit): vertical at ``y = +-b``
    (``v_z + y roll_rate``), lateral ``h1`` below the car-body CG (``v_y + h1 roll_rate``:
    a point at height h moves laterally by -h roll). ``v_z``, ``v_y`` above each bogie
    come from ``VelocityEstimator``; the roll rate is observed directly. Motor actions
    (``control="both"``) stay 0. On a curve ``for_env`` makes it curve-aware (``curve``,
    the params of ``agents.curving.QuasiStaticLateral``): the estimator takes the curve's
    quasi-static lateral acceleration off the lateral readings, so the actuators damp the
    car body's motion about its path through the curve instead of pushing against the
    curve itself (``curve_aware=False``: the plain skyhook). ``curving_gain`` ``g_c`` [N m]
    adds on a curve the lateral force ``g_c kappa`` on each bogie towards the curve's centre
    (``kappa`` the curvature at the bogie; the car body takes the reaction outwards), which
    relieves the leading outer wheel's flange (``agents.curving``).
    """

    def __init__(self, labels: tuple[str, ...], n_cars: int, n_action: int, ctrl_dt: float,
                 max_vertical_force: float, max_lateral_force: float,
                 secondary_half_spacing: float, h1: float,
                 c_vertical: float = SKYHOOK_VERTICAL_GAIN,
                 c_lateral: float = SKYHOOK_LATERAL_GAIN,
                 corner_hz: float = ESTIMATOR_CORNER_HZ, curve: dict | None = None,
                 curving_gain: float = 0.0):
        labels = tuple(labels)
        quasi_static = QuasiStaticLateral(**curve) if curve is not None else None
        if not (math.isfinite(curving_gain) and curving_gain >= 0.0):
            raise ValueError(f"curving_gain must be a finite number >= 0 N m, got "
                             f"{curving_gain!r}")
        if curving_gain and quasi_static is None:
            raise ValueError("curving_gain needs the curve (curve=..., built by for_env on a "
                             "curved alignment)")
        self.curving_gain = float(curving_gain)
        self.estimator = VelocityEstimator(labels, n_cars, ctrl_dt, corner_hz, quasi_static)
        self.roll = np.array([_index(labels, f"car {c} body roll rate") for c in range(n_cars)])
        if n_action < 6 * n_cars:
            raise ValueError("Skyhook needs the suspension actuators (control 'suspension' "
                             "or 'both')")
        self.n_cars = n_cars
        self.n_action = n_action
        self.state_width = self.estimator.width
        self.b = float(secondary_half_spacing)
        self.h1 = float(h1)
        self.c_vertical = float(c_vertical)
        self.c_lateral = float(c_lateral)
        self.f_vertical = float(max_vertical_force)
        self.f_lateral = float(max_lateral_force)
        self.params = {"labels": list(labels), "n_cars": n_cars, "n_action": n_action,
                       "ctrl_dt": ctrl_dt, "max_vertical_force": self.f_vertical,
                       "max_lateral_force": self.f_lateral, "secondary_half_spacing": self.b,
                       "h1": self.h1, "c_vertical": self.c_vertical,
                       "c_lateral": self.c_lateral, "corner_hz": corner_hz}
        if curve is not None:  # the keys only when used: earlier runs' params rebuild as saved
            self.params["curve"] = quasi_static.params
        if self.curving_gain:
            self.params["curving_gain"] = self.curving_gain
        """Constructor arguments (JSON-able): ``Skyhook(**params)`` rebuilds it."""

    @classmethod
    def for_env(cls, env, curve_aware: bool = True, **gains) -> Skyhook:
        """The skyhook of ``env`` with ``gains`` (``c_vertical``, ``c_lateral``,
        ``corner_hz``); on a curved alignment curve-aware unless ``curve_aware=False``."""
        cfg, labels = _env_parts(env)
        if not cfg.controls_suspension:
            raise ValueError(f"Skyhook needs control 'suspension' or 'both', got {cfg.control!r}")
        veh = cfg.scenario.vehicle
        n_cars = cfg.scenario.n_cars
        curve = None
        if curve_aware:
            offsets = body_sensor_offsets(veh, n_cars).reshape(-1)
            model = QuasiStaticLateral.for_env(cfg, labels, offsets)
            curve = model.params if model is not None else None
        return cls(labels, n_cars, _n_action(env), cfg.ctrl_dt,
                   cfg.max_vertical_force, cfg.max_lateral_force, veh.secondary_half_spacing,
                   veh.h1, curve=curve, **gains)

    def step(self, obs, state):
        v = self.estimator.update(obs, state)
        n = obs.shape[0]
        action = np.zeros((n, self.n_action))
        for c in range(self.n_cars):
            roll_rate = obs[:, self.roll[c]] * RATE_CARBODY
            for j in range(2):  # front, rear bogie
                vz = v[:, 4 * c + j]
                vy = v[:, 4 * c + 2 + j]
                k = 6 * c + 3 * j
                action[:, k] = -self.c_vertical * (vz + self.b * roll_rate) / self.f_vertical
                action[:, k + 1] = -self.c_vertical * (vz - self.b * roll_rate) / self.f_vertical
                action[:, k + 2] = -self.c_lateral * (vy + self.h1 * roll_rate) / self.f_lateral
        if self.curving_gain:
            # towards the centre on the bogie: +y for kappa > 0, and a positive action
            # pushes the bogie to -y
            kappa = self.estimator.curve.curvature(obs)
            for c in range(self.n_cars):
                for j in range(2):
                    action[:, 6 * c + 3 * j + 2] -= (self.curving_gain * kappa[:, 2 * c + j]
                                                     / self.f_lateral)
        return action, v


class GapPD(Controller):
    """Magnetic-gap regulation by the motor currents (``control="motor"`` or ``"both"``).

    PD law on the gap deviation ``e = Z - Z0`` of each motor: the current factor
    ``I/I0 = 1 + kp e + kd de/dt`` (a larger gap needs more attraction, which pulls the
    bogie towards the plate), ``de/dt`` from the difference of successive observed gaps
    through a first-order low-pass. State per motor: last deviation, filtered rate.
    Suspension actions (``control="both"``) stay 0.
    """

    def __init__(self, labels: tuple[str, ...], n_cars: int, n_action: int, ctrl_dt: float,
                 current_delta: float, kp: float = GAP_KP, kd: float = GAP_KD,
                 rate_corner_hz: float = GAP_RATE_CORNER_HZ):
        self.gap = np.array([_index(labels, f"car {c} motor {k} gap") for c in range(n_cars)
                             for k in range(2)])
        self.n_motor = self.gap.size
        if n_action < self.n_motor:
            raise ValueError("GapPD needs the motor currents (control 'motor' or 'both')")
        self.n_action = n_action
        self.first = n_action - self.n_motor  # motor actions come last
        self.state_width = 2 * self.n_motor
        self.dt = float(ctrl_dt)
        self.beta = math.exp(-2.0 * math.pi * rate_corner_hz * ctrl_dt)
        self.current_delta = float(current_delta)
        self.kp = float(kp)
        self.kd = float(kd)

    @classmethod
    def for_env(cls, env, **gains) -> GapPD:
        cfg, labels = _env_parts(env)
        if not cfg.controls_motors:
            raise ValueError(f"GapPD needs control 'motor' or 'both', got {cfg.control!r}")
        return cls(labels, cfg.scenario.n_cars, _n_action(env), cfg.ctrl_dt, cfg.current_delta,
                   **gains)

    def step(self, obs, state):
        m = self.n_motor
        e = obs[:, self.gap] * GAP
        e_last, rate = state[:, :m], state[:, m:]
        fresh = np.all(state == 0.0, axis=1)  # no previous gap: no rate yet
        diff = np.where(fresh[:, None], 0.0, (e - e_last) / self.dt)
        rate = self.beta * rate + (1.0 - self.beta) * diff
        action = np.zeros((obs.shape[0], self.n_action))
        action[:, self.first:] = (self.kp * e + self.kd * rate) / self.current_delta
        return action, np.concatenate([e, rate], axis=1)


CONTROLLERS = {"passive": Passive, "skyhook": Skyhook, "gap_pd": GapPD}
MODEL_BASED = ("lqr", "lqg", "preview")  # agents.lqr, agents.preview (imported on use:
# they build on this module)


def controller_class(name: str):
    """The class of a classical or model-based controller by name."""
    if name in MODEL_BASED:
        from agents import lqr, preview

        return {"lqr": lqr.LQR, "lqg": lqr.LQG, "preview": preview.Preview}[name]
    try:
        return CONTROLLERS[name]
    except KeyError:
        raise ValueError(f"unknown controller {name!r}; known: "
                         f"{', '.join((*CONTROLLERS, *MODEL_BASED))}") from None


def applicable(cfg) -> tuple[str, ...]:
    """Names of the controllers that apply to a configuration: passive; skyhook with the
    suspension actuators; gap PD with the motor currents; LQG always, LQR with
    ``observation="full"``, the preview LQ with ``wheelbase_preview``."""
    names = ["passive"]
    if cfg.controls_suspension:
        names.append("skyhook")
    if cfg.controls_motors:
        names.append("gap_pd")
    if cfg.observation == "full":
        names.append("lqr")
    names.append("lqg")
    if cfg.wheelbase_preview:
        names.append("preview")
    return tuple(names)


def classical_for(env) -> dict[str, Controller]:
    """The classical and model-based controllers that apply to the env, by name."""
    cfg, _ = _env_parts(env)
    return {name: controller_class(name).for_env(env) for name in applicable(cfg)}
