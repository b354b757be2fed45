"""LQR and LQG controllers of LimBridge-v0 on the linearised car (``agents.linear_model``).

Both minimise the reward's quadratic terms over one control step, car by car: the
car-body accelerations (weight ``w_carbody_acc``), the gap deviations (``w_gap``, the
bogie relative to the plate: ``CarLinearModel.track_outputs``) and the
actuator effort (``w_effort``), in the discrete-time form the zero-order hold of the
control step gives (``CarLinearModel.discretize``); the gain solves the discrete
algebraic Riccati equation (``scipy.linalg.solve_discrete_are``, with the cross term of
the acceleration's dependence on the inputs), ``a = -K x``.

The model carries the track under each wheelset and plate (``w``, the 16 interface
coordinates of the car) as slowly forgetting random walks: that is what the bridge
deflection and the irregularity look like to the car, and the track's offset moves the
car's equilibrium, so the gain acts on the car state and on ``w`` (the Riccati equation
of the augmented model; ``w`` is uncontrollable but stable). No observation holds ``w``:
a steady-state Kalman filter estimates it.

- ``LQG.for_env(env)``: the gain behind the Kalman filter on the sensor observation
  (``observation="sensors"``, or the full one), which estimates the car state and ``w``.
- ``LQR.for_env(env)`` needs ``observation="full"``: the car state (15 displacements,
  15 velocities, the actuator forces) is the observed one. The full observation also
  holds the bridge's modal coordinates ``q, q'``: their track-line motion under the car,
  ``w_b = G(x) q`` and ``w_b' = G(x) q' + v G'(x) q`` with the mode shapes at the car's
  current position (``agents.linear_model.BridgeInterface``), is known, and ``w`` splits
  into ``w_b`` and the irregularity ``w_r``, the only part left to the filter. The bridge
  modes are exogenous, slowly varying states of the model (under one car the deck's
  motion is its quasi-static deflection under the car's weight; the car's loading of the
  bridge and the modes' own dynamics are not modelled): the gain acts on ``w_b`` with
  the track's gain, ``K_w G(x)``, scheduled exactly on the car's position at every step,
  and on ``w_b'`` with the feedforward of the model whose track velocity is a state too
  (``track_rate_gain``: the primary dampers pass the deck's velocity to the bogies; a
  gain that took the moving dip under the car for a still offset would fight its
  motion). The filter predicts the car with the bridge's input ``E w_b + E_c w_b'``.
  ``LQR.for_env(env, bridge=False)`` leaves the bridge modes out.

``NoiseModel`` holds the filter's process and measurement noise levels (its design
covariances: set them to the sensor noise of the environment).

The Q/P term of the reward is not a quadratic form of the car state and is left out.
Both controllers are built for one load case (the car-body mass enters the model):
``load=None`` takes the environment's first one.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.linalg import solve_discrete_are

from agents.controllers import Controller, _env_parts, _n_action
from agents.curving import QuasiStaticLateral, car_offsets
from agents.linear_model import N_DOF, BridgeInterface, CarLinearModel, zoh_cost

TRACK_RATE_CORNER_HZ = 2.0  # forgetting of the track velocity in the bridge feedforward [Hz]


def lqr_gain(A, B, Q, R, N=None) -> np.ndarray:
    """Discrete LQR gain ``K`` (``a = -K x``) minimising ``sum x'Qx + 2x'Na + a'Ra``."""
    N = np.zeros((A.shape[0], B.shape[1])) if N is None else N
    P = solve_discrete_are(A, B, Q, R, s=N)
    return np.linalg.solve(R + B.T @ P @ B, B.T @ P @ A + N.T)


def track_rate_gain(model: CarLinearModel, rho: float, corner_hz: float) -> np.ndarray:
    """Gain over ``[x; w; w']`` of the model whose track also moves: ``w`` the forgetting
    random walk (``rho`` per step) driven by ``w'``, ``w'`` forgetting over ``1 / (2 pi
    corner_hz)``, entering the car through the primary springs (``E``) and dampers
    (``E_c``). The track states are uncontrollable, so the gain's ``[x; w]`` columns are
    the model's own gain; its ``w'`` columns are the feedforward on a known track
    velocity."""
    nx, nw = model.nx, model.E.shape[1]
    n = nx + 2 * nw
    A = np.zeros((n, n))
    A[:nx, :nx] = model.A
    A[:nx, nx:nx + nw] = model.E
    A[:nx, nx + nw:] = model.E_rate
    A[nx:nx + nw, nx + nw:] = np.eye(nw)
    A[nx + nw:, nx + nw:] = -2.0 * math.pi * corner_hz * np.eye(nw)
    B = np.vstack([model.B, np.zeros((2 * nw, model.nu))])
    Cz, Dz, wz = model.reward_outputs()
    CD = np.hstack([Cz, model.track_outputs(), np.zeros((Cz.shape[0], nw)), Dz])
    Ad, Bd, Wd = zoh_cost(A, B, CD.T @ (wz[:, None] * CD), model.dt)
    Ad[nx:nx + nw, nx:nx + nw] = rho * np.eye(nw)  # w forgets as in the filter's model
    R = Wd[n:, n:] + model.weights["effort"] / max(model.nu, 1) * np.eye(model.nu)
    return lqr_gain(Ad, Bd, Wd[:n, :n], R, Wd[:n, n:])


def kalman_gain(A, C, W, V) -> np.ndarray:
    """Steady-state gain ``L`` of the filter ``x = xp + L (y - C xp)`` for
    ``x_{k+1} = A x_k + noise(W)``, ``y_k = C x_k + noise(V)`` (the predicted covariance
    solves the dual Riccati equation)."""
    P = solve_discrete_are(A.T, C.T, W, V)
    return P @ C.T @ np.linalg.inv(C @ P @ C.T + V)


@dataclass(frozen=True)
class NoiseModel:
    """Noise levels of the LQG's Kalman filter (standard deviations per control step of the
    measurements, intensities of the process noise).

    Measurement noise, per sample: accelerometers (car body and bogies) [m/s^2], rate gyros
    [rad/s], stroke sensors [m], gap sensors [m], actuator force sensors [N]. Process
    noise: the track under each wheelset and plate drifts as a random walk of
    ``track_intensity`` [m/sqrt(s)] (rolls: divided by the contact half spacing) that
    forgets over ``1 / (2 pi track_corner_hz)``; unmodelled forces shake the car's
    velocities by ``acceleration_intensity`` [m/s^2 sqrt(s)].
    """

    accelerometer: float = 0.01  # [m/s^2]
    gyro: float = 1e-3  # [rad/s]
    stroke: float = 1e-4  # [m]
    gap: float = 1e-4  # [m]
    force: float = 10.0  # [N]
    track_intensity: float = 0.3  # [m/sqrt(s)] (agents.tune: the return is flat above it)
    track_corner_hz: float = 0.1  # [Hz]
    acceleration_intensity: float = 0.01  # [m/s^2 sqrt(s)]

    def __post_init__(self):
        for name, value in asdict(self).items():
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
                raise ValueError(f"NoiseModel.{name} must be a positive number, got {value!r}")

    def measurement_std(self, label: str) -> float:
        """Standard deviation of an observation entry's measurement in its own unit."""
        if " acc" in label:
            return self.accelerometer
        if label.endswith(" rate"):
            return self.gyro
        if " stroke " in label:
            return self.stroke
        if label.endswith(" gap"):
            return self.gap
        if " actuator force " in label:
            return self.force
        return self.stroke  # full-state displacements and velocities: stroke-sensor class


def _car_inputs(cfg, n_action: int, n_cars: int, model: CarLinearModel) -> np.ndarray:
    """(n_cars, nu) action index of each car's model input (suspension first, then motors)."""
    n_susp = model.n_act * n_cars
    cols = []
    for c in range(n_cars):
        idx = [c * model.n_act + a for a in range(model.n_act)]
        idx += [n_susp + c * model.n_motor + m for m in range(model.n_motor)]
        cols.append(idx)
    out = np.array(cols, dtype=np.int64).reshape(n_cars, model.nu)
    if out.size and out.max() >= n_action:
        raise ValueError("the env's actions do not match the control mode's actuators")
    return out


class _LinearController(Controller):
    """The model with the track states, the gain, each car's action and observation rows,
    the Kalman filter (the LQG's on the sensors, the LQR's on the full observation)."""

    def __init__(self, cfg, labels, n_action: int, load: str | None,
                 noise: NoiseModel | None):
        self.noise = NoiseModel() if noise is None else noise
        self.model = m = CarLinearModel.for_config(cfg, load)
        self.disc = d = m.discretize()
        self.n_cars = cfg.scenario.n_cars
        self.n_action = n_action
        self.inputs = _car_inputs(cfg, n_action, cfg.scenario.n_cars, m)
        self.labels = tuple(labels)
        nx, nw = m.nx, m.E.shape[1]
        self.nx, self.nz = nx, nx + nw
        # the track coordinates as slowly forgetting random walks
        rho = math.exp(-2.0 * math.pi * self.noise.track_corner_hz * d.dt)
        # the model with the track held over a step (its cost sees the gaps relative to
        # the plates), the track then forgetting
        dz = m.discretize_with_track()
        A = dz.A.copy()
        A[nx:, nx:] = rho * np.eye(nw)
        B = dz.B
        self.Az, self.Bz = A, B
        # the gain on the car state and the track under it: the track offset moves the
        # car's equilibrium, and a gain on the car state alone would fight it
        self.K = lqr_gain(A, B, dz.Q, dz.R, dz.N)
        half = float(cfg.scenario.vehicle.contact_half_spacing)
        track = np.array([self.noise.track_intensity / (half if nm.endswith("roll") else 1.0)
                          for nm in m.car.iface_names])
        W = np.zeros((self.nz, self.nz))
        W[nx:, nx:] = np.diag(track**2 * d.dt)
        vel = slice(N_DOF, 2 * N_DOF)
        W[vel, vel] = self.noise.acceleration_intensity**2 * d.dt * np.eye(N_DOF)
        self.index = [self._observed(c)[0] for c in range(self.n_cars)]
        _, cx, da, names = self._observed(0)
        if not names:
            raise ValueError("the observation has no entry of the car's state")
        C = np.zeros((len(names), self.nz))
        C[:, :nx] = cx
        # gaps see the plate: Z - Z0 = z_bogie - z_plate
        for r, name in enumerate(names):
            if name.endswith(" gap"):
                k = int(name.split()[-2])
                C[r, nx + m.car.iface_names.index(f"plate {k} z")] = -cx[r, m.car.motor_dofs[k, 0]]
        V = np.diag([(self.noise.measurement_std(nm) / m.observation_entry(nm, 0)[1]) ** 2
                     for nm in names])
        self.C, self.D = C, da
        self.W, self.V = W, V  # the filter's design covariances
        self.L = kalman_gain(A, C, W, V)
        # the sensor delay: the observation is ``delay`` control steps old; the filter
        # estimates the state it measures and the gain acts on that estimate carried
        # forward over the delay with the actions sent since (the last delay + 1 kept)
        self.delay = int(cfg.sensor_delay)
        self.state_width = self.n_cars * self.nz + (self.delay + 1) * n_action
        self._curve_model(cfg, cx)

    def _curve_model(self, cfg, cx: np.ndarray) -> None:
        """On a curve, the quasi-static state the curve holds each car in: the inertial force
        ``-m a_nc`` of the car body and the bogies at their stations (``agents.curving``)
        on the car's springs, ``u_qs = K^-1 f``. The filter and the gain then work on the
        deviation from it (what a suspension can change), the observation with its
        quasi-static part ``Cx x_qs`` taken off (which holds the lateral accelerometers'
        ``a_nc``: the model's acceleration of the held deflection). None on straight
        track."""
        veh = cfg.scenario.vehicle
        bodies = ("car body y", "front bogie y", "rear bogie y")
        along = (0.0, *veh.bogie_offsets())
        offsets = car_offsets(veh, self.n_cars, along).reshape(-1)
        self.curve = QuasiStaticLateral.for_env(cfg, self.labels, offsets)
        if self.curve is None:
            return
        car = self.model.car
        X = np.zeros((self.nx, len(bodies)))
        for j, name in enumerate(bodies):
            d = car.dof_names.index(name)
            f = np.zeros(N_DOF)
            f[d] = -car.M[d, d]
            X[:N_DOF, j] = np.linalg.solve(car.K, f)
        self.curve_rows = cx @ X  # (observed entries, 3): per unit a_nc of each body

    def _observed(self, c: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
        """Observation indices of car ``c`` that see the state, with their rows (Cx, Da)."""
        idx, cx, da, names = [], [], [], []
        for i, label in enumerate(self.labels):
            row = self.model.observation_row(label, c)
            if row is not None and np.any(row[0] != 0.0):
                idx.append(i)
                cx.append(row[0])
                da.append(row[1])
                names.append(label)
        return np.array(idx, dtype=np.int64), np.array(cx), np.array(da), names

    @classmethod
    def for_env(cls, env, load: str | None = None, noise: NoiseModel | None = None):
        cfg, labels = _env_parts(env)
        return cls(cfg, labels, _n_action(env), load, noise)

    def closed_loop_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the car's ``A - B K_x`` (stable: all inside |z| < 1)."""
        nx = self.nx
        return np.linalg.eigvals(self.disc.A - self.disc.B @ self.K[:, :nx])

    def observer_eigenvalues(self) -> np.ndarray:
        """Eigenvalues of the estimation error's dynamics ``(I - L C) A``."""
        return np.linalg.eigvals((np.eye(self.nz) - self.L @ self.C) @ self.Az)

    def _correct(self, c: int, z: np.ndarray, y: np.ndarray, a: np.ndarray,
                 drive=0.0) -> np.ndarray:
        """Filter step of car ``c``: predicted from the last estimate ``z``, action ``a``
        and the known input ``drive`` (n, nz), corrected with its observation entries
        ``y``."""
        pred = z @ self.Az.T + a @ self.Bz.T + drive
        return pred + (y - pred @ self.C.T - a @ self.D.T) @ self.L.T

    def _known(self, obs: np.ndarray, c: int):
        """Known input of car ``c``'s prediction, the known part of its track state and
        a feedforward action (all 0 here: nothing in the observation tells the track)."""
        return 0.0, 0.0, 0.0

    def step(self, obs, state):
        n, m = obs.shape[0], self.n_action
        z = state[:, :self.n_cars * self.nz].reshape(n, self.n_cars, self.nz)
        sent = state[:, self.n_cars * self.nz:]  # the last delay + 1 actions, oldest first
        last = sent[:, :m]  # the action before the measured state
        new = np.empty_like(z)
        track = np.zeros_like(z)
        ff = np.zeros((n, self.n_cars, self.K.shape[0]))
        a_nc = self.curve.acceleration(obs) if self.curve is not None else None
        for c in range(self.n_cars):
            drive, track[:, c], ff[:, c] = self._known(obs, c)
            y = obs[:, self.index[c]]
            if a_nc is not None:  # the deviation from the curve's quasi-static state
                y = y - a_nc[:, 3 * c:3 * c + 3] @ self.curve_rows.T
            new[:, c] = self._correct(c, z[:, c], y, last[:, self.inputs[c]], drive)
        now = new
        for j in range(1, self.delay + 1):  # carried over the delay
            now = now @ self.Az.T + np.stack([sent[:, j * m:(j + 1) * m][:, self.inputs[c]]
                                              for c in range(self.n_cars)], axis=1) @ self.Bz.T
        action = np.zeros((n, self.n_action))
        a = -np.einsum("uz,ncz->ncu", self.K, now + track) - ff
        for c in range(self.n_cars):
            action[:, self.inputs[c]] = a[:, c]
        action = np.clip(action, -1.0, 1.0)
        return action, np.concatenate([new.reshape(n, -1), sent[:, m:], action], axis=1)


class LQG(_LinearController):
    """The LQR gain behind the steady-state Kalman filter on the observation (module
    docstring); filter state per car: the car state and the track coordinates ``w``, with
    the last action in the controller's state."""


class LQR(_LinearController):
    """Full-state LQR on ``observation="full"``: the car state is the observed one; only the
    track under the wheels, which no observation holds, comes from the filter."""

    def __init__(self, cfg, labels, n_action: int, load: str | None = None,
                 noise: NoiseModel | None = None, bridge: BridgeInterface | None = None,
                 track_rate_corner_hz: float = TRACK_RATE_CORNER_HZ):
        super().__init__(cfg, labels, n_action, load, noise)
        _, cx, _, _ = self._observed(0)
        if cx.size == 0 or np.linalg.matrix_rank(cx) < self.nx:
            raise ValueError("LQR needs the car state in the observation (observation='full'); "
                             "use LQG on the sensors")
        self.pinv = np.linalg.pinv(cx)
        self.bridge = bridge
        if bridge is not None:  # the bridge's input to the car over a step
            nw = self.nz - self.nx
            self.E_bridge = np.zeros((self.nz, nw))
            self.E_bridge[:self.nx] = self.disc.E
            self.E_bridge_rate = np.zeros((self.nz, nw))
            self.E_bridge_rate[:self.nx] = self.model.discrete_rate_input()
            self.K_rate_model = track_rate_gain(self.model, self.Az[self.nx, self.nx],
                                                track_rate_corner_hz)
            self.K_rate = self.K_rate_model[:, self.nz:]  # the feedforward on w_b'

    @classmethod
    def for_env(cls, env, load: str | None = None, noise: NoiseModel | None = None,
                bridge: bool = True):
        """The LQR of ``env``; ``bridge=False`` leaves the bridge modes of the observation
        out (the bridge's motion is then part of the filter's ``w``)."""
        cfg, labels = _env_parts(env)
        return cls(cfg, labels, _n_action(env), load, noise,
                   BridgeInterface.for_env(env) if bridge else None)

    def _known(self, obs, c):
        if self.bridge is None:
            return 0.0, 0.0, 0.0
        w, wd = self.bridge.motion(obs, c)
        track = np.zeros((obs.shape[0], self.nz))
        track[:, self.nx:] = w
        return w @ self.E_bridge.T + wd @ self.E_bridge_rate.T, track, wd @ self.K_rate.T

    def _correct(self, c, z, y, a, drive=0.0):
        new = super()._correct(c, z, y, a, drive)
        new[:, :self.nx] = y @ self.pinv.T
        return new
