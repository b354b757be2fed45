"""Lateral dynamics on rigid straight track: wheelsets guided by their creep contacts.

Models (``LateralModel``), all assembled from the project's bodies and springs
(``limenv.vehicle.assembly``, ``limenv.vehicle.car``):

- ``free_wheelset``: one wheelset, lateral and yaw free, no suspension;
- ``rigid_bogie``: a bogie frame carrying two wheelsets with their primary yaw and lateral
  motion locked (two DOF: the frame's lateral and yaw);
- ``lateral_car``: the paper's car, body and two bogies (lateral, roll, yaw) and four
  wheelsets (lateral, yaw), 17 DOF, with Table 1's primary and secondary springs and
  dampers, their longitudinal stiffness (``VehicleConfig``), the roll stiffness of the
  linearised LIM attraction (limenv.lim.linear_stiffness) and, with ``tilt_gravity`` (the
  default, as ``Scenario.tilt_gravity``), the gravitational stiffness of the tilted bodies
  (``_gravity_stiffness``).

The vertical and pitch motions decouple from these on straight symmetric track. Wheelsets
keep their static wheel loads (limenv.vehicle.car, LIM attraction included); their roll
from the contact geometry is not fed back into the suspension.

Equation: ``M q'' + C q' + K q = W^T g(W q, W q')`` with ``W`` picking each wheelset's
(y, psi) and ``g`` the guidance forces (limenv.vehicle.guidance). Time integration: Newmark's
average acceleration (trapezoidal, A-stable, so the creep damping f/V of order 1e6 N s/m
needs no small step). The tangent of ``g`` at the centred state (``C_t, K_t``) is part of
the constant effective matrix; the rest of ``g`` is iterated per step to a relative
tolerance (``integrate_lateral``). Stability: the eigenvalues of the state matrix of the
linearised system (``lateral_eigenvalues``) and, independently, the decay of a small initial
disturbance in the nonlinear time integration (``decay_ratio``); the critical speed is where
either changes sign (``critical_speed_eigen``, ``critical_speed_scan``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from limenv import validation as v
from limenv.lim import linear_stiffness
from limenv.vehicle.assembly import CoordinateStiffness, RigidBody, assemble, preload_stiffness
from limenv.vehicle.car import (
    _lim_car_bodies,
    _lim_car_springs,
    _longitudinal_springs,
    build_car,
    check_flag,
    lim_attraction,
    static_tensions,
)
from limenv.vehicle.config import VehicleConfig
from limenv.vehicle.guidance import (
    GuidanceModel,
    linear_guidance,
    tangent_guidance,
    wheelset_guidance_curved,
)


@dataclass(frozen=True)
class LateralModel:
    """Constant matrices of a lateral model and its wheelset map."""

    dof_names: tuple[str, ...]
    M: np.ndarray  # (n, n)
    C: np.ndarray  # (n, n) suspension damping
    K: np.ndarray  # (n, n) suspension stiffness
    W: np.ndarray  # (2 n_ws, n): rows 2l, 2l+1 give wheelset l's y and psi
    wheel_loads: np.ndarray  # (n_ws, 2) static P_L, P_R [N]

    @property
    def n(self) -> int:
        return len(self.dof_names)

    @property
    def n_wheelsets(self) -> int:
        return self.W.shape[0] // 2


def _wheelset_yaw_inertia(cfg: VehicleConfig) -> float:
    """A wheelset is a body of revolution about its axle: its yaw inertia equals its roll
    inertia (Table 1's J_w)."""
    return cfg.wheelset_roll_inertia


def free_wheelset(cfg: VehicleConfig | None = None, load: str = "AW2") -> LateralModel:
    """One wheelset (Table 1 mass, yaw inertia = roll inertia), lateral and yaw free, with
    the static wheel loads of the car's leading wheelset."""
    cfg = VehicleConfig() if cfg is None else cfg
    loads = build_car(cfg, load).static_wheel_loads[:1]
    return LateralModel(dof_names=("wheelset y", "wheelset yaw"),
                        M=np.diag([cfg.wheelset_mass, _wheelset_yaw_inertia(cfg)]),
                        C=np.zeros((2, 2)), K=np.zeros((2, 2)), W=np.eye(2), wheel_loads=loads)


def rigid_bogie(cfg: VehicleConfig | None = None, load: str = "AW2") -> LateralModel:
    """A bogie frame with both wheelsets rigidly attached (primary lateral and yaw locked):
    wheelset l at x_l = +-d has y_l = y + x_l psi and psi_l = psi."""
    cfg = VehicleConfig() if cfg is None else cfg
    d = cfg.wheelbase_half
    mw, jw = cfg.wheelset_mass, _wheelset_yaw_inertia(cfg)
    mass = cfg.bogie_mass + 2.0 * mw
    yaw = cfg.bogie_yaw_inertia + 2.0 * jw + 2.0 * mw * d * d
    W = np.array([[1.0, d], [0.0, 1.0], [1.0, -d], [0.0, 1.0]])
    loads = build_car(cfg, load).static_wheel_loads[:2]
    return LateralModel(dof_names=("bogie y", "bogie yaw"), M=np.diag([mass, yaw]),
                        C=np.zeros((2, 2)), K=np.zeros((2, 2)), W=W, wheel_loads=loads)


def _suspension_tensions(cfg: VehicleConfig, load: str) -> list[float]:
    """Static tensions [N] of the car's suspension springs (``_lim_car_springs``'s order),
    negative in compression: the full car (limenv.vehicle.car.build_car's bodies) in
    equilibrium on rigid, perfect track under gravity and the static LIM attraction, as
    build_car computes them for its gravitational stiffness (``gravity_stiffness``)."""
    body, bogies, wheelsets, plates = _lim_car_bodies(cfg, load)
    springs = _lim_car_springs(cfg, body, bogies, wheelsets)
    n_free, n = 15, 31
    asm = assemble([body, *bogies, *wheelsets, *plates], springs, n)
    load_u = np.zeros(n_free)
    for rb in (body, *bogies):
        load_u[rb.coords[3]] -= rb.mass * cfg.gravity
    for bogie in bogies:
        load_u[bogie.coords[3]] -= cfg.lim.design_force
    return static_tensions(asm, springs, n_free, load_u)


def _gravity_stiffness(cfg: VehicleConfig, load: str, springs, bogies, n: int) -> np.ndarray:
    """Gravitational stiffness (n, n) of the lateral model's tilted bodies: the preloads of
    the suspension ``springs`` (``_lim_car_springs`` on the model's bodies) and of the LIM
    attraction, each turned with the body it stands on
    (limenv.vehicle.assembly.preload_stiffness), with the static tensions of the full car
    (``_suspension_tensions``) and the attraction ``F_0`` towards a plate that, on rigid
    track, neither moves nor rolls (a body without coordinates). The vertical motions are
    absent here, which drops nothing: the preloads' second-order elongation of a vertical
    spring has no term in a vertical displacement (``preload_stiffness``), so this is the
    full car's gravitational stiffness restricted to the lateral coordinates, the rails'
    and plates' held at zero; the wheelset's roll and yaw carry none (its vertical springs
    do not tilt with its yaw, and its roll is the track's). On the car it is (W_c the
    car-body weight, W_t a bogie's; limenv.vehicle.car.gravity_stiffness) -W_c h1 on the
    car-body roll, -(W_c / 2 + W_t + F_0) h3 + W_c h2 / 2 on a bogie's, and the lateral
    components -W theta of the weights carried on tilted supports."""
    plates = [RigidBody(f"plate {m}", 0.0, (0.0, 0.0, 0.0), (-1, -1, -1, -1, -1))
              for m in range(len(bogies))]
    extra = lim_attraction(bogies, plates, cfg.lim.design_force)
    elements = list(springs) + [e for e, _ in extra]
    tensions = _suspension_tensions(cfg, load) + [t for _, t in extra]
    return preload_stiffness(elements, tensions, n)


def lateral_car(cfg: VehicleConfig | None = None, load: str = "AW2",
                tilt_gravity: bool = True) -> LateralModel:
    """The paper's car in its lateral DOF (module docstring): car body (y, roll, yaw) 0..2,
    bogie j (y, roll, yaw) 3 + 3j.., wheelset l (y, yaw) 9 + 2l, 10 + 2l. ``tilt_gravity``
    adds the gravitational stiffness of the tilted bodies (``_gravity_stiffness``; the
    project car's, limenv.vehicle.car.build_car); without it gravity is the constant wheel
    loads only."""
    cfg = VehicleConfig() if cfg is None else cfg
    v.one_of("load", load, ("AW0", "AW2"))
    tilt_gravity = check_flag("tilt_gravity", tilt_gravity)
    j_roll, j_pitch, j_yaw = cfg.car_body_inertia_for(load)
    body = RigidBody("car body", cfg.car_body_mass_for(load), (j_roll, j_pitch, j_yaw),
                     (0, 1, 2, -1, -1))
    bogies = [RigidBody(f"bogie {j}", cfg.bogie_mass,
                        (cfg.bogie_roll_inertia, cfg.bogie_pitch_inertia, cfg.bogie_yaw_inertia),
                        (3 + 3 * j, 4 + 3 * j, 5 + 3 * j, -1, -1)) for j in range(2)]
    jw = _wheelset_yaw_inertia(cfg)
    wheelsets = [RigidBody(f"wheelset {l}", cfg.wheelset_mass, (cfg.wheelset_roll_inertia, 0.0, jw),
                           (9 + 2 * l, -1, 10 + 2 * l, -1, -1)) for l in range(4)]
    n = 17
    suspension = _lim_car_springs(cfg, body, bogies, wheelsets)
    springs = suspension + _longitudinal_springs(cfg, body, bogies, wheelsets)
    lim_roll = []
    J = linear_stiffness(cfg.lim)
    for j, bogie in enumerate(bogies):
        G = np.zeros((3, n))
        G[2, bogie.coords[1]] = 1.0  # slope across the motor = bogie roll (plate on rigid track)
        lim_roll.append(CoordinateStiffness(f"lim {j}", G, J))
    asm = assemble([body, *bogies, *wheelsets], springs, n, lim_roll)
    K = asm.K + _gravity_stiffness(cfg, load, suspension, bogies, n) if tilt_gravity else asm.K
    W = np.zeros((8, n))
    for l in range(4):
        W[2 * l, 9 + 2 * l] = 1.0
        W[2 * l + 1, 10 + 2 * l] = 1.0
    names = tuple(f"{b.name} {m}" for b in (body, *bogies) for m in ("y", "roll", "yaw"))
    names += tuple(f"wheelset {l} {m}" for l in range(4) for m in ("y", "yaw"))
    return LateralModel(dof_names=names, M=asm.M, C=asm.C, K=K, W=W,
                        wheel_loads=build_car(cfg, load).static_wheel_loads)


def _check_guidance(model: LateralModel, guidance: GuidanceModel) -> None:
    if guidance.n_wheelsets != model.n_wheelsets:
        raise ValueError(f"guidance has {guidance.n_wheelsets} wheelsets, the model "
                         f"{model.n_wheelsets}")


def contact_tangent(model: LateralModel, guidance: GuidanceModel, speed: float,
                    law: str = "tangent"):
    """(C_t, K_t) over the model's DOF: ``W^T diag(C_l) W`` of every wheelset's guidance
    tangent (``law="tangent"``: of the full law, saturation included; ``"linear"``:
    Kalker's linear law, ``linear_guidance``)."""
    _check_guidance(model, guidance)
    v.one_of("law", law, ("tangent", "linear"))
    fn = tangent_guidance if law == "tangent" else linear_guidance
    n = model.n
    Ct, Kt = np.zeros((n, n)), np.zeros((n, n))
    for l in range(model.n_wheelsets):
        Cl, Kl = fn(guidance, speed, l)
        Wl = model.W[2 * l:2 * l + 2]
        Ct += Wl.T @ Cl @ Wl
        Kt += Wl.T @ Kl @ Wl
    return Ct, Kt


def lateral_eigenvalues(model: LateralModel, guidance: GuidanceModel, speed: float,
                        law: str = "tangent") -> np.ndarray:
    """Eigenvalues [1/s] of the linearised system's state matrix at ``speed`` [m/s]."""
    Ct, Kt = contact_tangent(model, guidance, speed, law)
    n = model.n
    Minv = np.linalg.inv(model.M)
    A = np.zeros((2 * n, 2 * n))
    A[:n, n:] = np.eye(n)
    A[n:, :n] = -Minv @ (model.K + Kt)
    A[n:, n:] = -Minv @ (model.C + Ct)
    return np.linalg.eigvals(A)


@njit(cache=True)
def _guidance_all(q, qd, W, speed, r0, b, loads, coef, friction, clearance, flange_k, y0, dy,
                  table, curve, out):
    """W^T g(W q - o, W q') + f into ``out`` (n,); ``curve`` = (kappa, o, f): the track's
    curvature, the offsets ``o`` (2 n_ws) of the wheelsets' (y, psi) on it and the
    constant forces ``f`` (n) of the curve (``simulate``)."""
    kappa, offset, f_curve = curve
    n = q.shape[0]
    out[:] = 0.0
    for l in range(loads.shape[0]):
        y = psi = yd = psid = 0.0
        for i in range(n):
            y += W[2 * l, i] * q[i]
            psi += W[2 * l + 1, i] * q[i]
            yd += W[2 * l, i] * qd[i]
            psid += W[2 * l + 1, i] * qd[i]
        fy, mz, _, _ = wheelset_guidance_curved(y - offset[2 * l], psi - offset[2 * l + 1], yd,
                                                psid, speed, r0, b, loads[l, 0], loads[l, 1],
                                                coef[l, 0], coef[l, 1], friction, clearance,
                                                flange_k, y0, dy, table, kappa)
        for i in range(n):
            out[i] += W[2 * l, i] * fy + W[2 * l + 1, i] * mz
    for i in range(n):
        out[i] += f_curve[i]


@njit(cache=True)
def integrate_lateral(mats, q0, qd0, dt, n_steps, speed, contact, curve, tol, max_iter, q_out):
    """Newmark average acceleration of ``M q'' + C q' + K q = W^T g(W q, W q')`` written as
    ``M q'' + (C + Ct) q' + (K + Kt) q = W^T g + Ct q' + Kt q`` with the guidance tangent
    ``Ct, Kt`` on the left, so that ``Khat_inv = (K + Kt + 2/dt (C + Ct) + 4/dt^2 M)^-1`` is
    constant; per step the right side is iterated until the change of q is below ``tol``
    times its size (plus 1e-12 m). Writes q at every step into ``q_out`` (n_steps + 1, n);
    returns the most iterations a step took, or -1 if a step did not converge in
    ``max_iter``. ``mats`` = (M, C, K, Ct, Kt, Khat_inv, W); ``contact`` = (r0, b, loads,
    coef, friction, clearance, flange_k, y0, dy, table) and ``curve`` = (kappa, offsets,
    forces), the arguments of ``_guidance_all``.
    """
    M, C, K, Ct, Kt, Khat_inv, W = mats
    r0, b, loads, coef, friction, clearance, flange_k, y0, dy, table = contact
    n = q0.shape[0]
    Cp = C + Ct
    q = q0.copy()
    qd = qd0.copy()
    g = np.zeros(n)
    _guidance_all(q, qd, W, speed, r0, b, loads, coef, friction, clearance, flange_k, y0, dy,
                  table, curve, g)
    qdd = np.linalg.solve(M, g - C @ qd - K @ q)
    q_out[0] = q
    worst = 0
    a0, a1 = 4.0 / (dt * dt), 2.0 / dt
    q_new = q.copy()
    qd_new = qd.copy()
    for step in range(n_steps):
        hist = M @ (a0 * q + (2.0 * a1) * qd + qdd) + Cp @ (a1 * q + qd)
        converged = False
        for it in range(max_iter):
            _guidance_all(q_new, qd_new, W, speed, r0, b, loads, coef, friction, clearance,
                          flange_k, y0, dy, table, curve, g)
            q_next = Khat_inv @ (hist + g + Ct @ qd_new + Kt @ q_new)
            change = 0.0
            size = 1e-12
            for i in range(n):
                change = max(change, abs(q_next[i] - q_new[i]))
                size = max(size, abs(q_next[i]))
            q_new = q_next
            qd_new = a1 * (q_new - q) - qd
            if change <= tol * size + 1e-12:
                converged = True
                worst = max(worst, it + 1)
                break
        if not converged:
            return -1
        qdd = a0 * (q_new - q - dt * qd) - qdd
        q = q_new.copy()
        qd = qd_new.copy()
        q_out[step + 1] = q
    return worst


@dataclass(frozen=True)
class LateralRun:
    """A time integration: q at every step."""

    time: np.ndarray  # (n_steps + 1,) [s]
    q: np.ndarray  # (n_steps + 1, n)
    speed: float  # [m/s]
    iterations: int  # the most iterations a step took

    @property
    def distance(self) -> np.ndarray:
        """Distance run [m]."""
        return self.speed * self.time


def simulate(model: LateralModel, guidance: GuidanceModel, speed: float, q0, duration: float,
             dt: float = 1e-3, qd0=None, tol: float = 1e-10, max_iter: int = 50,
             curvature: float = 0.0, cant_deficiency: float = 0.0,
             stations=None) -> LateralRun:
    """Integrate the model on rigid track at ``speed`` [m/s] from ``q0`` (and ``qd0``,
    default at rest relative to the track) for ``duration`` [s].

    On a curve of constant ``curvature`` [1/m] (positive to the left) the coordinates are
    in the track-following frame at the model's reference point (limenv.sim.curve): the
    wheelsets at the ``stations`` x_l [m] ahead of it (default 0; ``rigid_bogie``'s are
    +-d) see the track's centre line ``kappa x_l^2 / 2`` to the side and its tangent turned
    by ``kappa x_l``, their creepages the curvature terms of
    ``limenv.vehicle.guidance.wheelset_guidance_curved``, and every DOF named ``... y`` the
    lateral force ``-m a_nc`` with ``a_nc = cant_deficiency`` [m/s^2], the uncompensated
    acceleration ``V^2 kappa - g h / (2 b0)`` (0: balanced cant)."""
    _check_guidance(model, guidance)
    speed = v.positive("speed", speed)
    duration = v.positive("duration", duration)
    dt = v.in_range("dt", dt, 0.0, 0.1, lo_open=True)
    q0 = np.asarray(q0, dtype=float).copy()
    qd0 = np.zeros(model.n) if qd0 is None else np.asarray(qd0, dtype=float).copy()
    for name, arr in (("q0", q0), ("qd0", qd0)):
        if arr.shape != (model.n,) or not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} must be {model.n} finite values, got {arr!r}")
    n_steps = int(round(duration / dt))
    Ct, Kt = contact_tangent(model, guidance, speed)
    Khat = model.K + Kt + (2.0 / dt) * (model.C + Ct) + (4.0 / dt ** 2) * model.M
    geo = guidance.geometry
    q_out = np.zeros((n_steps + 1, model.n))
    mats = (model.M, model.C, model.K, Ct, Kt, np.linalg.inv(Khat), model.W)
    contact = (float(geo.wheel_radius), float(geo.half_spacing), guidance.loads,
               guidance.coefficients, float(guidance.friction),
               float(guidance.flangeway_clearance), float(guidance.flange_stiffness),
               float(geo.y0), float(geo.dy), geo.table)
    kappa = v.in_range("curvature", curvature, -0.02, 0.02)
    a_nc = v.in_range("cant_deficiency", cant_deficiency, -5.0, 5.0)
    x_l = (np.zeros(model.n_wheelsets) if stations is None
           else np.asarray(stations, dtype=float).ravel())
    if x_l.shape != (model.n_wheelsets,) or not np.all(np.isfinite(x_l)):
        raise ValueError(f"stations must be {model.n_wheelsets} finite positions in m, got "
                         f"{stations!r}")
    offset = np.column_stack([0.5 * kappa * x_l ** 2, kappa * x_l]).ravel()
    lateral = np.array([name.endswith(" y") for name in model.dof_names])
    f_curve = -a_nc * (model.M @ lateral.astype(float))
    worst = integrate_lateral(mats, q0, qd0, dt, n_steps, speed, contact,
                              (float(kappa), offset, f_curve), tol, max_iter, q_out)
    if worst < 0:
        raise RuntimeError(f"the contact iteration did not converge in {max_iter} iterations "
                           f"at {speed} m/s; reduce dt")
    return LateralRun(time=dt * np.arange(n_steps + 1), q=q_out, speed=speed, iterations=worst)


def wavelength(distance: np.ndarray, signal: np.ndarray, skip: int = 1) -> float:
    """Mean wavelength [m] between the upward zero crossings of ``signal`` along
    ``distance`` (linear interpolation), leaving out the first ``skip`` crossings."""
    s = np.asarray(signal, dtype=float)
    idx = np.nonzero((s[:-1] < 0.0) & (s[1:] >= 0.0))[0]
    x = distance[idx] - s[idx] * (distance[idx + 1] - distance[idx]) / (s[idx + 1] - s[idx])
    x = x[skip:]
    if x.size < 2:
        raise ValueError("fewer than two upward zero crossings: run longer")
    return float((x[-1] - x[0]) / (x.size - 1))


def growth_rate(run: LateralRun, dofs, start: float = 0.5) -> float:
    """Exponential growth rate [1/s] of the oscillation of the DOF ``dofs``: the slope of
    the log of the successive peaks of their Euclidean norm after the fraction ``start`` of
    the run (negative: decaying). Watching several DOF (every wheelset) matters: modes of
    nearly equal frequency (the two bogies' hunting) may live on different wheelsets."""
    s = np.sqrt(np.sum(run.q[:, np.atleast_1d(dofs)] ** 2, axis=1))
    k0 = int(start * s.size)
    a = s[k0:]
    peaks = np.nonzero((a[1:-1] > a[:-2]) & (a[1:-1] >= a[2:]))[0] + 1
    if peaks.size < 3:
        raise ValueError("fewer than three peaks: run longer")
    t = run.time[k0:][peaks]
    return float(np.polyfit(t, np.log(a[peaks] + 1e-300), 1)[0])


def max_real_part(model: LateralModel, guidance: GuidanceModel, speed: float,
                  law: str = "tangent") -> float:
    """Largest real part of the linearised system's eigenvalues [1/s]."""
    return float(np.max(lateral_eigenvalues(model, guidance, speed, law).real))


def critical_speed_eigen(model: LateralModel, guidance: GuidanceModel, speeds,
                         law: str = "tangent") -> float:
    """Lowest speed [m/s] of the grid ``speeds`` (ascending) at which an eigenvalue of the
    linearised system crosses into the right half-plane, refined between grid points; nan
    if none does."""
    speeds = np.asarray(speeds, dtype=float)
    growth = [max_real_part(model, guidance, s, law) for s in speeds]
    for k in range(1, len(speeds)):
        if growth[k - 1] < 0.0 <= growth[k]:
            from scipy.optimize import brentq  # here: a slow import

            return float(brentq(lambda s: max_real_part(model, guidance, s, law),
                                speeds[k - 1], speeds[k], xtol=1e-3))
    return math.nan


def decays(run: LateralRun, dofs) -> bool:
    """Whether the initial disturbance of ``dofs`` dies out: its oscillation decays
    (``growth_rate`` < 0) and ends below its initial size (a run that grew into a flange
    limit cycle has a growth rate of about zero, but not a small amplitude)."""
    s = np.sqrt(np.sum(run.q[:, np.atleast_1d(dofs)] ** 2, axis=1))
    tail = s[int(0.9 * s.size):].max()
    return growth_rate(run, dofs) < 0.0 and tail < s[0]


def critical_speed_scan(model: LateralModel, guidance: GuidanceModel, speeds, q0, duration,
                        dofs, dt: float = 1e-3, tol_speed: float = 0.1) -> float:
    """Lowest speed [m/s] at which the initial disturbance ``q0`` no longer ``decays`` in
    the time integration: the first such speed of the ascending grid ``speeds``, bisected
    against the last decaying one to ``tol_speed``; nan if it decays at every speed."""
    speeds = np.asarray(speeds, dtype=float)

    def unstable(s):
        return not decays(simulate(model, guidance, s, q0, duration, dt), dofs)

    lo = None
    for s in speeds:
        if unstable(s):
            if lo is None:
                return float(s)
            hi = s
            while hi - lo > tol_speed:
                mid = 0.5 * (lo + hi)
                lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
            return 0.5 * (lo + hi)
        lo = s
    return math.nan


def limit_cycle_speed(model: LateralModel, guidance: GuidanceModel, speed_above: float,
                      dofs, duration: float = 30.0, dt: float = 1e-3, step: float = 0.05,
                      tol_speed: float = 0.5) -> float:
    """Nonlinear critical speed [m/s]: the lowest speed at which the hunting limit cycle
    (flange contact) persists. Started from a small disturbance at ``speed_above`` (above
    the linear critical speed, where it grows into the cycle), the speed is lowered by the
    fraction ``step`` per run, each run starting from the previous one's end state, until
    the cycle dies out; then bisected to ``tol_speed`` from the last persisting state. nan
    if no cycle forms at ``speed_above``. Below the linear critical speed and above this one,
    a large enough disturbance (a lateral impact, a track defect) starts hunting that a
    small one does not (subcritical bifurcation)."""
    speed_above = v.positive("speed_above", speed_above)
    step = v.in_range("step", step, 0.0, 0.5, lo_open=True)
    q0 = np.zeros(model.n)
    q0[np.atleast_1d(dofs)] = 0.5 * guidance.flangeway_clearance
    run = simulate(model, guidance, speed_above, q0, duration, dt)
    if decays(run, dofs):
        return math.nan

    def continue_at(speed, run):
        qd = (run.q[-1] - run.q[-2]) / dt
        return simulate(model, guidance, speed, run.q[-1], duration, dt, qd0=qd)

    hi, alive = speed_above, run
    while True:
        lo = hi * (1.0 - step)
        trial = continue_at(lo, alive)
        if decays(trial, dofs):
            break
        hi, alive = lo, trial
    while hi - lo > tol_speed:
        mid = 0.5 * (lo + hi)
        trial = continue_at(mid, alive)
        if decays(trial, dofs):
            lo = mid
        else:
            hi, alive = mid, trial
    return 0.5 * (lo + hi)
