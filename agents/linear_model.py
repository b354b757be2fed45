"""The linearised car of LimBridge-v0 for model-based controllers (LQR, LQG).

One car on a rigid, perfect track (the wheelsets and reaction plates at rest), built from
the simulator's own vehicle matrices (``limenv.vehicle.build_car``: ``M``, ``C``, ``K``
with the LIM attraction's tangent stiffness at the design gap and rated current, and the
actuator force columns ``actuator_B``), in first-order form

    x = [u (15 DOF), u' (15), f_act (6, when the suspension is controlled)]
    x' = A x + B a + E w,    a = the env's actions of the car (in [-1, 1])

- ``M u'' + C u' + K u = B_act f_act + B_I a_motor - K_uw w``: ``u`` the 15 car DOF
  (``CarModel.dof_names``), ``w`` the 16 interface coordinates (wheelsets y, roll, z;
  plates z, roll) as a disturbance;
- the actuator lag ``f_act' = (F_max a_susp - f_act) / actuator_tau`` (without states
  when ``actuator_tau`` is 0: ``f_act = F_max a_susp``);
- the motor current ``I/I0 = 1 + current_delta a_motor`` changes the attraction by
  ``(I/I0)^2``, to first order ``2 current_delta F0 a_motor`` on the bogie (pulling it
  down: ``limenv.lim.lim_generalized_forces``).

Outputs are rows over (x, a): the car-body accelerations of the reward (centre and above
each bogie, vertical ``z - x pitch`` and lateral ``y + x yaw``), the gap deviations, and
every entry of the sensor or full observation, scaled as the environment scales it
(``limenv.env.observation``). ``discretize`` gives the exact zero-order-hold model of one
control step and the step's mean reward weights (Van Loan 1978, "Computing integrals
involving the matrix exponential", IEEE TAC 23(3)).

The bridge is not part of the car model: its motion under the wheels enters like the
track irregularity, through ``w``. Where the observation holds the bridge's modal
coordinates (``observation="full"``), ``BridgeInterface`` gives that motion: the
track-line mode shapes at each interface coordinate at the car's current position (paper
Eq. 10, ``w_b = G(x) q``, ``w_b' = G(x) q' + v G'(x) q``), the input ``E w + E_c w'`` of
the bridge to the car (``E_c = -M^-1 C_uw``, the primary dampers). The car matrices are
those of the rigid wheel-rail contact whatever the environment's ``contact``: the elastic
contact adds wheelset and rail modes far above the car-body band; the creep contact's
wheelset lateral and yaw motion (the kinematic mode, a few Hz) is left out too, so on it
the wheelsets' lateral motion reaches the LQG as part of the unknown track input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from limenv.env.observation import (
    ACC_BOGIE,
    ACC_CARBODY,
    DECK_DISP,
    DECK_VEL,
    DISP,
    GAP,
    POSITION_LABEL,
    RATE_CARBODY,
    SPEED,
    STROKE,
    VEL,
    ObservationMap,
)
from limenv.env.reward import ACC_REF, GAP_REF
from limenv.lim import lim_force_checked
from limenv.vehicle import build_car

N_DOF = 15


@dataclass(frozen=True)
class DiscreteModel:
    """``x_{k+1} = A x_k + B a_k + E w_k`` over one control step (zero-order hold), with
    the step's mean reward ``x' Q x + 2 x' N a + a' R a``."""

    A: np.ndarray
    B: np.ndarray
    E: np.ndarray
    Q: np.ndarray
    N: np.ndarray
    R: np.ndarray
    dt: float


def zoh_cost(A: np.ndarray, B: np.ndarray, W: np.ndarray, dt: float):
    """Discrete model and mean cost of a zero-order-hold step (Van Loan's block exponential).

    ``W`` ((n+m) x (n+m)) weighs ``[x; a]`` in the continuous cost; returns ``(Ad, Bd, Wd)``
    with ``Wd = (1/dt) int_0^dt Phi(s)' W Phi(s) ds`` and ``Phi(s) = expm([[A, B],[0, 0]] s)``,
    so ``[x; a]' Wd [x; a]`` is the mean of the continuous cost over the step.
    """
    n, m = B.shape
    Abar = np.zeros((n + m, n + m))
    Abar[:n, :n] = A
    Abar[:n, n:] = B
    big = np.zeros((2 * (n + m), 2 * (n + m)))
    big[:n + m, :n + m] = -Abar.T
    big[:n + m, n + m:] = W
    big[n + m:, n + m:] = Abar
    F = expm(big * dt)
    phi = F[n + m:, n + m:]
    Wd = phi.T @ F[:n + m, n + m:] / dt
    return phi[:n, :n], phi[:n, n:], 0.5 * (Wd + Wd.T)


class CarLinearModel:
    """The linearised car of one environment configuration (module docstring).

    ``CarLinearModel.for_config(env_config, load)``; ``load`` defaults to the first load
    case of the configuration.
    """

    def __init__(self, vehicle, load: str, control: str, ctrl_dt: float, actuator_tau: float,
                 max_vertical_force: float, max_lateral_force: float, current_delta: float,
                 weights: dict[str, float]):
        car = build_car(vehicle, load, include_lim_stiffness=True)
        self.car = car
        self.load = load
        self.dt = float(ctrl_dt)
        self.suspension = control in ("suspension", "both")
        self.motors = control in ("motor", "both")
        self.dof_names = car.dof_names
        na = car.actuator_B.shape[1]
        self.n_act = na if self.suspension else 0
        self.n_motor = car.motor_dofs.shape[0] if self.motors else 0
        self.lagged = self.suspension and actuator_tau > 0.0
        self.nx = 2 * N_DOF + (self.n_act if self.lagged else 0)
        self.nu = self.n_act + self.n_motor
        self.force_limit = np.array([max_lateral_force if "lateral" in nm else max_vertical_force
                                     for nm in car.actuator_names])
        Minv = np.linalg.inv(car.M)
        # generalized forces of the inputs: actuator forces (per unit action), currents
        Bf = car.actuator_B * self.force_limit  # (15, na), force per unit action
        f0 = lim_force_checked(0.0, 0.0, 0.0, 1.0, vehicle.lim).force
        BI = np.zeros((N_DOF, self.n_motor))
        for m in range(self.n_motor):
            BI[car.motor_dofs[m, 0], m] = -2.0 * current_delta * f0
        # the acceleration u'' = Au x + Bu a
        Au = np.zeros((N_DOF, self.nx))
        Au[:, :N_DOF] = -Minv @ car.K
        Au[:, N_DOF:2 * N_DOF] = -Minv @ car.C
        Bu = np.zeros((N_DOF, self.nu))
        if self.lagged:
            Au[:, 2 * N_DOF:] = Minv @ car.actuator_B
        elif self.suspension:
            Bu[:, :self.n_act] = Minv @ Bf
        Bu[:, self.n_act:] = Minv @ BI
        self.acc_x, self.acc_a = Au, Bu
        A = np.zeros((self.nx, self.nx))
        A[:N_DOF, N_DOF:2 * N_DOF] = np.eye(N_DOF)
        A[N_DOF:2 * N_DOF] = Au
        B = np.zeros((self.nx, self.nu))
        B[N_DOF:2 * N_DOF] = Bu
        if self.lagged:
            lag = 1.0 / actuator_tau
            A[2 * N_DOF:, 2 * N_DOF:] = -lag * np.eye(self.n_act)
            B[2 * N_DOF:, :self.n_act] = lag * np.diag(self.force_limit)
        self.A, self.B = A, B
        E = np.zeros((self.nx, car.n_iface))
        E[N_DOF:2 * N_DOF] = -Minv @ car.K_uw
        self.E = E
        Ec = np.zeros((self.nx, car.n_iface))
        Ec[N_DOF:2 * N_DOF] = -Minv @ car.C_uw
        self.E_rate = Ec  # input of the interface velocities w' (primary dampers)
        self.weights = dict(weights)

    @classmethod
    def for_config(cls, cfg, load: str | None = None) -> CarLinearModel:
        """The model of an ``EnvConfig`` (``env.unwrapped.config``)."""
        return cls(cfg.scenario.vehicle, cfg.load_cases[0] if load is None else load, cfg.control,
                   cfg.ctrl_dt, cfg.scenario.actuator_tau, cfg.max_vertical_force,
                   cfg.max_lateral_force, cfg.current_delta,
                   {"carbody_acc": cfg.w_carbody_acc, "gap": cfg.w_gap, "effort": cfg.w_effort})

    # -- rows over (x, a) -------------------------------------------------------------
    def _dof(self, name: str) -> int:
        return self.dof_names.index(name)

    def _zero_row(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros(self.nx), np.zeros(self.nu)

    def displacement(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        cx, ca = self._zero_row()
        cx[self._dof(name)] = 1.0
        return cx, ca

    def velocity(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        cx, ca = self._zero_row()
        cx[N_DOF + self._dof(name)] = 1.0
        return cx, ca

    def acceleration(self, weights: dict[str, float]) -> tuple[np.ndarray, np.ndarray]:
        """Rows of ``sum_name weight * u''_name``."""
        g = np.zeros(N_DOF)
        for name, w in weights.items():
            g[self._dof(name)] += w
        return g @ self.acc_x, g @ self.acc_a

    def carbody_acceleration(self, direction: str, x: float) -> tuple[np.ndarray, np.ndarray]:
        """Car-body acceleration at ``x`` from the centre (CG height): vertical
        ``z - x pitch``, lateral ``y + x yaw`` [m/s^2]."""
        return self.acceleration(self._carbody_point(direction, x))

    @staticmethod
    def _carbody_point(direction: str, x: float) -> dict[str, float]:
        if direction == "vertical":
            return {"car body z": 1.0, "car body pitch": -x}
        return {"car body y": 1.0, "car body yaw": x}

    def stroke(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        """Secondary stroke at actuator ``a``: ``actuator_B[:, a] . u`` [m]."""
        cx, ca = self._zero_row()
        cx[:N_DOF] = self.car.actuator_B[:, a]
        return cx, ca

    def gap_deviation(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        """Gap at motor ``m``'s centre minus the design gap: bogie z (plate at rest) [m]."""
        return self.displacement(self.dof_names[self.car.motor_dofs[m, 0]])

    def actuator_force(self, a: int) -> tuple[np.ndarray, np.ndarray]:
        """Actuator force ``a`` [N] (the lag state, or the command without lag)."""
        cx, ca = self._zero_row()
        if self.lagged:
            cx[2 * N_DOF + a] = 1.0
        else:
            ca[a] = self.force_limit[a]
        return cx, ca

    def motor_current(self, m: int) -> tuple[np.ndarray, np.ndarray]:
        """The motor's current observation entry ``(I/I0 - 1) / current_delta``: its action."""
        cx, ca = self._zero_row()
        ca[self.n_act + m] = 1.0
        return cx, ca

    def reward_outputs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Rows ``(Cz, Dz)`` of the quadratic reward terms and their weights: the six
        car-body accelerations (mean, over ``ACC_REF``) and the gap deviations (mean over
        the motors, over ``GAP_REF``). The Q/P term is left out (it is not a quadratic
        form of the car state)."""
        bogie_x = float(self.car.motor_offset[0])
        rows, weight = [], []
        for direction in ("vertical", "lateral"):
            for x in (0.0, bogie_x, -bogie_x):
                rows.append(self.carbody_acceleration(direction, x))
                weight.append(self.weights["carbody_acc"] / (6.0 * ACC_REF**2))
        n_motor = self.car.motor_dofs.shape[0]
        for m in range(n_motor):
            rows.append(self.gap_deviation(m))
            weight.append(self.weights["gap"] / (n_motor * GAP_REF**2))
        Cz = np.array([r[0] for r in rows])
        Dz = np.array([r[1] for r in rows])
        return Cz, Dz, np.array(weight)

    def observation_row(self, label: str, car: int = 0) -> tuple[np.ndarray, np.ndarray] | None:
        """Rows of the observation entry ``label`` of car ``car``, scaled as the
        environment scales it, or None for an entry the model does not hold (speed,
        position, bridge modes, another car's)."""
        entry = self.observation_entry(label, car)
        if entry is None:
            return None
        (cx, ca), scale = entry
        return cx / scale, ca / scale

    def observation_entry(self, label: str, car: int = 0):
        """``((Cx, Da), scale)``: the physical rows of an observation entry of car ``car``
        and the environment's scale of it (observation = physical value / scale), or None
        (``observation_row``)."""
        prefix = f"car {car} "
        if not label.startswith(prefix):
            return None
        name = label[len(prefix):]
        bogie_x = float(self.car.motor_offset[0])
        where = {"front": bogie_x, "rear": -bogie_x}
        parts = name.split()
        row, scale = None, 1.0
        if name.startswith("body ") and name.endswith((" acc front", " acc rear")):
            row, scale = self.carbody_acceleration(parts[1], where[parts[-1]]), ACC_CARBODY
        elif name in ("body roll rate", "body pitch rate"):
            row, scale = self.velocity(f"car body {parts[1]}"), RATE_CARBODY
        elif name.endswith(" bogie vertical acc") or name.endswith(" bogie lateral acc"):
            motion = "z" if parts[2] == "vertical" else "y"
            row, scale = self.acceleration({f"{parts[0]} bogie {motion}": 1.0}), ACC_BOGIE
        elif parts[0] == "stroke":
            row, scale = self.stroke(int(parts[1])), STROKE
        elif parts[0] == "motor" and parts[-1] == "gap":
            row, scale = self.gap_deviation(int(parts[1])), GAP
        elif parts[0] == "motor" and parts[-1] == "current" and self.motors:
            row = self.motor_current(int(parts[1]))
        elif name.startswith("actuator force "):
            a = int(parts[-1])
            row, scale = self.actuator_force(a), self.force_limit[a]
        elif parts[-1] in ("u", "ud") and " ".join(parts[:-1]) in self.dof_names:
            dof = " ".join(parts[:-1])
            row = self.displacement(dof) if parts[-1] == "u" else self.velocity(dof)
            scale = DISP if parts[-1] == "u" else VEL
        return None if row is None else (row, scale)

    def track_outputs(self) -> np.ndarray:
        """Rows over ``w`` of the reward outputs (``reward_outputs``' order): the car-body
        accelerations' direct dependence on the track (``E``'s rows of the car-body
        DOF: none, the car body has no spring to the track) and the gaps' plates, ``Z -
        Z0 = z_bogie - z_plate``."""
        bogie_x = float(self.car.motor_offset[0])
        rows = []
        for direction in ("vertical", "lateral"):
            for x in (0.0, bogie_x, -bogie_x):
                g = np.zeros(N_DOF)
                for name, w in self._carbody_point(direction, x).items():
                    g[self._dof(name)] += w
                rows.append(g @ self.E[N_DOF:2 * N_DOF])
        for m in range(self.car.motor_dofs.shape[0]):
            row = np.zeros(self.E.shape[1])
            row[self.car.motor_iface[m, 0]] = -1.0
            rows.append(row)
        return np.array(rows)

    def discretize_with_track(self) -> DiscreteModel:
        """``discretize`` of the model with the track ``w`` as states held over the step:
        ``z = [x; w]``, ``A = [[A, E], [0, I]]``, the reward's weights over ``z`` (the gaps
        relative to the plates, ``track_outputs``); ``E`` is empty."""
        Cz, Dz, wz = self.reward_outputs()
        nw = self.E.shape[1]
        CD = np.hstack([Cz, self.track_outputs(), Dz])
        W = CD.T @ (wz[:, None] * CD)
        A = np.zeros((self.nx + nw, self.nx + nw))
        A[:self.nx, :self.nx] = self.A
        A[:self.nx, self.nx:] = self.E
        B = np.vstack([self.B, np.zeros((nw, self.nu))])
        Ad, Bd, Wd = zoh_cost(A, B, W, self.dt)
        n = self.nx + nw
        R = Wd[n:, n:] + self.weights["effort"] / max(self.nu, 1) * np.eye(self.nu)
        return DiscreteModel(Ad, Bd, np.zeros((n, 0)), Wd[:n, :n], Wd[:n, n:], R, self.dt)

    def discretize(self) -> DiscreteModel:
        """The zero-order-hold model of one control step with the step's mean reward
        weights (the effort term ``w_effort mean(a^2)`` on every action, the per-step
        reward's own mean)."""
        Cz, Dz, wz = self.reward_outputs()
        CD = np.hstack([Cz, Dz])
        W = CD.T @ (wz[:, None] * CD)
        Ad, Bd, Wd = zoh_cost(self.A, self.B, W, self.dt)
        _, Ed, _ = zoh_cost(self.A, self.E, np.zeros((self.nx + self.E.shape[1],) * 2),
                            self.dt)
        n = self.nx
        R = Wd[n:, n:] + self.weights["effort"] / max(self.nu, 1) * np.eye(self.nu)
        return DiscreteModel(Ad, Bd, Ed, Wd[:n, :n], Wd[:n, n:], R, self.dt)

    def discrete_rate_input(self) -> np.ndarray:
        """``E_c`` over one control step with ``w'`` held (zero-order hold)."""
        m = self.E_rate.shape[1]
        return zoh_cost(self.A, self.E_rate, np.zeros((self.nx + m,) * 2), self.dt)[1]


class BridgeInterface:
    """The bridge's track-line motion at the interface coordinates of each car, from the
    modal coordinates of the full observation (module docstring).

    ``BridgeInterface.for_env(env)`` (None when the observation holds no bridge modes);
    ``motion(obs, car)`` returns ``(w_b, w_b')`` per observation row, in the order of the
    car's interface coordinates (``CarModel.iface_names``); 0 off the bridge.
    """

    def __init__(self, batch, labels: tuple[str, ...]):
        sh = batch.shared
        self.shape = np.asarray(sh.shape)  # (n_elem, component, cubic coefficient, mode)
        self.elem_len = float(sh.elem_len)
        self.length = float(sh.bridge_len)
        self.comp = np.asarray(sh.iface_comp)
        self.iface_off = np.asarray(sh.iface_off, dtype=float)
        self.car_off = np.asarray(sh.car_off, dtype=float)
        n_modes = self.shape.shape[3]
        # modes below a component's first one have no amplitude in it
        self.active = np.arange(n_modes)[None, :] >= np.asarray(sh.comp_start)[self.comp][:, None]
        peak = ObservationMap.mode_peaks(self.shape, self.elem_len)
        number = np.asarray(batch.kept_modes) + 1  # the solver's modal order
        self.q_index = np.array([labels.index(f"bridge mode {k} q") for k in number])
        self.qd_index = np.array([labels.index(f"bridge mode {k} qd") for k in number])
        self.q_per_obs = DECK_DISP / peak  # q = observation * this (ObservationMap's scales)
        self.qd_per_obs = DECK_VEL / peak
        self.x_index = labels.index(POSITION_LABEL)
        self.v_index = labels.index("speed")

    @classmethod
    def for_env(cls, env) -> BridgeInterface | None:
        base = getattr(env, "unwrapped", env)
        base = getattr(base, "venv", base)
        while not hasattr(base, "batch") and hasattr(base, "venv"):
            base = base.venv
        labels = tuple(base.observation_labels)
        if not any(label.startswith("bridge mode ") for label in labels):
            return None
        return cls(base.batch, labels)

    def shapes(self, x_front: float, car: int) -> tuple[np.ndarray, np.ndarray]:
        """Mode shapes ``G`` and their x-derivatives ``G'`` (n_iface, n_modes) at the
        interface coordinates of car ``car`` with the front axle at ``x_front``."""
        x = x_front + self.car_off[car] + self.iface_off
        on = (x >= 0.0) & (x <= self.length)
        e = np.clip((x / self.elem_len).astype(np.int64), 0, self.shape.shape[0] - 1)
        s = (x - e * self.elem_len)[:, None]
        c = self.shape[e, self.comp]  # (n_iface, 4, n_modes)
        G = c[:, 0] + c[:, 1] * s + c[:, 2] * s**2 + c[:, 3] * s**3
        dG = c[:, 1] + 2.0 * c[:, 2] * s + 3.0 * c[:, 3] * s**2
        mask = self.active & on[:, None]
        return np.where(mask, G, 0.0), np.where(mask, dG, 0.0)

    def motion(self, obs: np.ndarray, car: int) -> tuple[np.ndarray, np.ndarray]:
        """``(w_b, w_b')`` (n, n_iface) of observation rows ``obs`` (n, m)."""
        n = obs.shape[0]
        q = obs[:, self.q_index] * self.q_per_obs
        qd = obs[:, self.qd_index] * self.qd_per_obs
        x_front = obs[:, self.x_index] * self.length
        v = obs[:, self.v_index] * SPEED
        w = np.zeros((n, self.comp.size))
        wd = np.zeros_like(w)
        for r in range(n):
            G, dG = self.shapes(float(x_front[r]), car)
            w[r] = G @ q[r]
            wd[r] = G @ qd[r] + v[r] * (dG @ q[r])
        return w, wd
