"""Constant matrices of one car for the coupled solver (the CarModel contract).

Free DOF u: per body b (0 car body, 1 front bogie, 2 rear bogie) the motions (y, roll, yaw, z,
pitch) at index 5b + j. Prescribed interface coordinates w (paper Eq. 12, wheel-track
assumption): wheelsets l = 0..3 front to rear (y, roll, z) at 3l..3l+2, then the reaction plate
under motor m = 0 (front), 1 (rear) as (z, roll) at 12 + 2m, 13 + 2m.

Vehicle equation (u measured from the static equilibrium on a rigid, perfect track, motors at
the design gap):  M u'' + C u' + K u = -K_uw w - C_uw w' + actuator_B f_act + f_lim,
where f_lim carries the change of the LIM generalized forces from their static values (rows
motor_dofs, see limenv.lim.lim_generalized_forces). Force exerted by the car on the track at
interface coordinate k (z up):
    f_k = f_static_k - (K_uw^T u + K_ww w + C_uw^T u' + C_ww w' + M_ww w'')_k
plus, at the plate coordinates, the change of the LIM reaction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from limenv import validation as v
from limenv.lim import linear_stiffness
from limenv.vehicle.assembly import (
    MOTIONS,
    Assembly,
    CoordinateStiffness,
    RigidBody,
    SpringDamper,
    assemble,
    preload_stiffness,
)
from limenv.vehicle.config import VehicleConfig

BODY_NAMES = ("car body", "front bogie", "rear bogie")
COMPONENT_LATERAL, COMPONENT_ROLL, COMPONENT_VERTICAL = 0, 1, 2  # bridge track_table codes


@dataclass(frozen=True)
class CarModel:
    """One car's constant matrices and interface metadata (see the module docstring)."""

    dof_names: tuple[str, ...]
    M: np.ndarray  # (n_free, n_free) [kg, kg m^2]
    C: np.ndarray  # (n_free, n_free)
    K: np.ndarray  # (n_free, n_free)
    K_uw: np.ndarray  # (n_free, n_iface)
    C_uw: np.ndarray  # (n_free, n_iface)
    K_ww: np.ndarray  # (n_iface, n_iface)
    C_ww: np.ndarray  # (n_iface, n_iface)
    M_ww: np.ndarray  # (n_iface, n_iface) diagonal inertia of the prescribed bodies
    f_static: np.ndarray  # (n_iface,) static force on the track, z up [N, N m]
    iface_names: tuple[str, ...]
    iface_component: np.ndarray  # (n_iface,) int: 0 lateral, 1 roll, 2 vertical
    iface_offset: np.ndarray  # (n_iface,) x from the car centre, positive forward [m]
    iface_irregular: np.ndarray  # (n_iface,) bool: follows the rail irregularity (wheelsets)
    motor_dofs: np.ndarray  # (n_motor, 3) int: free-DOF indices (z, roll, pitch) of the bogie
    motor_iface: np.ndarray  # (n_motor, 2) int: interface indices (z, roll) of the plate
    motor_offset: np.ndarray  # (n_motor,) x of the motor centres from the car centre [m]
    wheelset_iface: np.ndarray  # (n_ws, 3) int: interface indices (y, roll, z); -1 if absent
    wheelset_offset: np.ndarray  # (n_ws,) x of the wheelsets from the car centre [m]
    contact_half_spacing: float  # B, half the wheel-rail contact spacing [m]
    actuator_B: np.ndarray  # (n_free, n_act) generalized forces of unit actuator forces
    actuator_names: tuple[str, ...]
    static_wheel_loads: np.ndarray  # (n_ws, 2) P_L, P_R incl. the LIM attraction [N]
    static_wheel_loads_without_lim: np.ndarray  # (n_ws, 2) P_L, P_R from gravity alone [N]
    static_lim_force: np.ndarray  # (n_motor,) attraction in the static state [N]
    lim_params: np.ndarray  # LimConfig.kernel_params() of the motors (empty without motors)
    mass: float  # total car mass incl. wheelsets [kg]
    length: float  # car length (= car spacing in a train) [m]
    gravity: float  # [m/s^2]
    load: str
    includes_lim_stiffness: bool  # K holds the linearised LIM attraction (modal analysis only)
    # elastic wheel-rail contact (limenv.vehicle.hertz_car); none on the rigid track of Eq. 12
    contact_rows: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (n_ws*2,
    # n_free) wheel minus rail vertical displacement at each contact (left, right per wheelset)
    contact: object = None  # the HertzContact of the wheels, or None (rigid)
    # creep contact (limenv.vehicle.creep_car); none on the rigid and Hertz cars
    creep_rows: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))  # (n_ws*2,
    # n_free) lateral displacement of the wheelset at its contacts (less the deck's) and yaw
    creep: object = None  # the CreepContact of the wheels, or None
    creep_coefficients: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 4)))
    # (n_ws, 2, 4) Kalker's f11, f22, f23, f33 of each wheel at its static load
    creep_damping: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (n_ws, 2)
    # the linear creep damping in the matrices: lateral [N s/m], yaw [N m s]
    creep_speed: float = 0.0  # the speed the creep damping is for [m/s]
    creep_jacobian: np.ndarray = field(default_factory=lambda: np.zeros((0, 2, 2)))
    # (n_ws, 2, 2) d E / d(y, psi) of the linear law at that speed and the step's dt

    @property
    def n_free(self) -> int:
        return len(self.dof_names)

    @property
    def n_iface(self) -> int:
        return len(self.iface_names)

    @property
    def static_axle_loads(self) -> np.ndarray:
        """(n_ws,) static load per wheelset incl. the LIM attraction [N]."""
        return self.static_wheel_loads.sum(axis=1)


def split_wheel_loads(force_z, moment_roll, half_spacing: float):
    """Left/right wheel loads (positive in compression) from the force of a wheelset on the track.

    force_z: vertical force on the track (z up, negative when pressing down) [N]; moment_roll:
    roll moment on the track about x [N m]; the wheels act at y = +-half_spacing, so
    force_z = -(P_L + P_R) and moment_roll = half_spacing (P_R - P_L).
    """
    fz = np.asarray(force_z, dtype=float)
    mr = np.asarray(moment_roll, dtype=float)
    return 0.5 * (-fz - mr / half_spacing), 0.5 * (-fz + mr / half_spacing)


def sway_and_yaw_modes(placed: list[tuple[RigidBody, float]], n_free: int) -> np.ndarray:
    """(n_free, 2) the free DOF of a rigid lateral translation and of a rigid yaw rotation
    about the vertical axis at x = 0 of every body in ``placed`` (each with the x of its centre
    from the car centre [m]): the motions a car with no static lateral stiffness to the track
    (the creep car, whose wheelsets are held laterally only by the contact) makes freely."""
    modes = np.zeros((n_free, 2))
    for body, x in placed:
        iy, _, iyaw, _, _ = body.coords
        if 0 <= iy < n_free:
            modes[iy] = (1.0, x)  # y_b = Y + x psi
        if 0 <= iyaw < n_free:
            modes[iyaw, 1] = 1.0
    return modes


def _static_displacement(asm: Assembly, n_free: int, load_u: np.ndarray,
                         free_modes: np.ndarray | None = None) -> np.ndarray:
    """The free DOF's static displacement u_s (K u_s = load_u) on a rigid track (w = 0).

    free_modes (n_free, r): a basis of the null space of K (motions with no static stiffness,
    ``sway_and_yaw_modes``). The equilibrium then exists only for loads that do no work on them
    (checked) and holds for u_s plus any of them; the bordered system
    [[K, N], [N^T, 0]] [u_s, lam] = [load_u, 0] picks the one with N^T u_s = 0."""
    blocks = asm.partition(n_free)
    if free_modes is None:
        return np.linalg.solve(blocks["K"], load_u)
    N = np.asarray(free_modes, dtype=float)
    work = N.T @ load_u
    scale = np.linalg.norm(load_u) * np.linalg.norm(N, axis=0)
    if np.any(np.abs(work) > 1e-12 * scale):
        raise ValueError(f"the static loads do work {work.tolist()} on the motions without "
                         "static stiffness: the car has no static equilibrium on the track")
    r = N.shape[1]
    N = N * np.abs(blocks["K"]).max()  # the constraint rows on the scale of K
    bordered = np.block([[blocks["K"], N], [N.T, np.zeros((r, r))]])
    return np.linalg.solve(bordered, np.concatenate([load_u, np.zeros(r)]))[:n_free]


def _static_interface_forces(asm: Assembly, n_free: int, load_u: np.ndarray,
                             load_w: np.ndarray, free_modes: np.ndarray | None = None
                             ) -> np.ndarray:
    """Force on the track in static equilibrium on a rigid track (w = 0) under external loads
    load_u on the free and load_w on the prescribed bodies: the static displacement u_s
    (``_static_displacement``, with the free modes if any); each prescribed body passes its
    own load and the suspension force -K_uw^T u_s on to the track. The force on the track
    does not depend on the free modes' share of u_s: they strain no spring (K_uw^T N = 0)."""
    u_static = _static_displacement(asm, n_free, load_u, free_modes)
    return load_w - asm.partition(n_free)["K_uw"].T @ u_static


def check_flag(name: str, value) -> bool:
    """A True/False argument (numpy booleans accepted), else a TypeError naming it."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise TypeError(f"{name} must be True or False, got {value!r}")


def lim_attraction(bogies, plates, force: float) -> list[tuple[SpringDamper, float]]:
    """The static LIM attraction as preloaded elements (tension ``force``) from each bogie's
    centre to its plate, along the plate's normal: the attraction turns with the plate's
    roll and pulls the bogie towards the high side of a tilted plate (``gravity_stiffness``).
    The model's motor acts at the bogie's CG (limenv.lim.gap_variables), so no moment arm."""
    up = (0.0, 0.0, 1.0)
    return [(SpringDamper(f"lim attraction {m}", bogie, (0.0, 0.0, 0.0), plate,
                          (0.0, 0.0, 0.0), up, 0.0, 0.0), float(force))
            for m, (bogie, plate) in enumerate(zip(bogies, plates, strict=True))]


def gravity_stiffness(asm: Assembly, springs, n_free: int, load_u: np.ndarray,
                      extra=(), free_modes: np.ndarray | None = None) -> np.ndarray:
    """Gravitational (geometric) stiffness of the car over all coordinates q: the static
    forces of the suspension springs ``springs`` in equilibrium on a rigid, perfect track
    under the loads ``load_u`` (gravity and the static LIM attraction on the free DOF), plus
    the ``extra`` (element, tension) pairs, each turned with the body it stands on
    (limenv.vehicle.assembly.preload_stiffness, where the terms are derived).

    Gravity enters the coordinates of this model (displacements of the CGs in fixed axes)
    only through these preloads: its potential sum m g z_CG is linear in them. For the
    Table 1 car this gives, with W_c the car-body weight, W_t a bogie's, F_0 a motor's
    attraction and theta the roll angles:

    - car-body roll and pitch: -W_c h1 (the car body stands on the secondary springs h1
      below its CG), its roll coupled to each bogie's roll by +W_c h1 / 2;
    - car-body lateral: -W_c (theta_front bogie + theta_rear bogie) / 2 (the weight turns
      with the bogies it stands on), the opposite force on the bogies;
    - bogie roll: +W_c h2 / 2 (the car-body load lowered by the bogie's roll) and
      -(W_c / 2 + W_t + F_0) h3 (the bogie on the primary springs, h3 below its CG), its
      roll coupled to its wheelsets' by (W_c / 2 + W_t + F_0) h3 / 2 each;
    - bogie lateral: -(W_c / 2 + W_t + F_0) theta_wheelsets / 2 each (the load it carries
      turns with the wheelsets) and +F_0 theta_plate (the attraction normal to the plate);
    - the wheelsets: the opposite forces and the moments; the wheelset's own
      gravitational stiffness on its rails (contact angles) is the creep contact's
      (limenv.vehicle.guidance), the Hertz springs and the rail pads carry none here.

    On a track rolled by theta (a cross-level) the whole car rolled with it leaves the
    springs unstrained, but the loads then have lateral components along the tilted
    supports: the car moves to the low side on its lateral springs, until their shear
    carries W theta, and rolls further on its suspension (the -W h terms). ``free_modes``:
    the motions without static stiffness (``_static_displacement``), which strain no spring.
    """
    n = asm.K.shape[0]
    tensions = static_tensions(asm, springs, n_free, load_u, free_modes)
    elements = list(springs) + [e for e, _ in extra]
    tensions += [t for _, t in extra]
    return preload_stiffness(elements, tensions, n)


def static_tensions(asm: Assembly, springs, n_free: int, load_u: np.ndarray,
                    free_modes: np.ndarray | None = None) -> list[float]:
    """Static tensions [N] of ``springs`` (negative in compression) in the car's equilibrium
    on a rigid, perfect track under the loads ``load_u`` on the free DOF
    (``_static_displacement``)."""
    n = asm.K.shape[0]
    q_static = np.zeros(n)
    q_static[:n_free] = _static_displacement(asm, n_free, load_u, free_modes)
    return [s.stiffness * float(s.row(n) @ q_static) for s in springs]


def _lim_car_bodies(cfg: VehicleConfig, load: str):
    j_roll, j_pitch, j_yaw = cfg.car_body_inertia_for(load)
    body = RigidBody("car body", cfg.car_body_mass_for(load), (j_roll, j_pitch, j_yaw),
                     (0, 1, 2, 3, 4))
    bogies = [RigidBody(BODY_NAMES[1 + j], cfg.bogie_mass,
                        (cfg.bogie_roll_inertia, cfg.bogie_pitch_inertia, cfg.bogie_yaw_inertia),
                        tuple(5 + 5 * j + k for k in range(5)))
              for j in range(2)]
    n_free = 15
    wheelsets = [RigidBody(f"wheelset {l}", cfg.wheelset_mass, (cfg.wheelset_roll_inertia, 0.0, 0.0),
                           (n_free + 3 * l, n_free + 3 * l + 1, -1, n_free + 3 * l + 2, -1))
                 for l in range(4)]
    plates = [RigidBody(f"plate {m}", 0.0, (0.0, 0.0, 0.0),
                        (-1, n_free + 13 + 2 * m, -1, n_free + 12 + 2 * m, -1))
              for m in range(2)]
    return body, bogies, wheelsets, plates


def _lim_car_springs(cfg: VehicleConfig, body, bogies, wheelsets) -> list[SpringDamper]:
    """Paper assumption (3): per side one vertical and one lateral spring-damper at each stage."""
    up, left = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)
    b, a = cfg.secondary_half_spacing, cfg.primary_half_spacing
    springs = []
    for j, (bogie, xj) in enumerate(zip(bogies, cfg.bogie_offsets(), strict=True)):
        for side, sy in (("L", 1.0), ("R", -1.0)):
            p_body = (xj, sy * b, -cfg.h1)  # h1 below the car-body CG
            p_bogie = (0.0, sy * b, cfg.h2)  # h2 above the bogie CG
            springs.append(SpringDamper(f"secondary vertical {j}{side}", body, p_body, bogie,
                                        p_bogie, up, cfg.secondary_vertical_stiffness,
                                        cfg.secondary_vertical_damping))
            springs.append(SpringDamper(f"secondary lateral {j}{side}", body, p_body, bogie,
                                        p_bogie, left, cfg.secondary_lateral_stiffness,
                                        cfg.secondary_lateral_damping))
    for l, (ws, xl) in enumerate(zip(wheelsets, cfg.axle_offsets(), strict=True)):
        j = 0 if xl > 0.0 else 1
        x_local = xl - cfg.bogie_offsets()[j]
        for side, sy in (("L", 1.0), ("R", -1.0)):
            p_bogie = (x_local, sy * a, -cfg.h3)  # h3 below the bogie CG, at axle height
            p_ws = (0.0, sy * a, 0.0)
            springs.append(SpringDamper(f"primary vertical {l}{side}", bogies[j], p_bogie, ws,
                                        p_ws, up, cfg.primary_vertical_stiffness,
                                        cfg.primary_vertical_damping))
            springs.append(SpringDamper(f"primary lateral {l}{side}", bogies[j], p_bogie, ws,
                                        p_ws, left, cfg.primary_lateral_stiffness,
                                        cfg.primary_lateral_damping))
    return springs


def _longitudinal_springs(cfg: VehicleConfig, body, bogies, wheelsets) -> list[SpringDamper]:
    """The longitudinal stiffness of the secondary and primary springs (``VehicleConfig``'s
    assumed values; Table 1 has none), for the models with free wheelset yaw."""
    forward = (1.0, 0.0, 0.0)
    springs = []
    for j, (bogie, xj) in enumerate(zip(bogies, cfg.bogie_offsets(), strict=True)):
        for side, sy in (("L", 1.0), ("R", -1.0)):
            yb = sy * cfg.secondary_half_spacing
            springs.append(SpringDamper(f"secondary longitudinal {j}{side}", body,
                                        (xj, yb, -cfg.h1), bogie, (0.0, yb, cfg.h2), forward,
                                        cfg.secondary_longitudinal_stiffness,
                                        cfg.secondary_longitudinal_damping))
    for l, (ws, xl) in enumerate(zip(wheelsets, cfg.axle_offsets(), strict=True)):
        j = 0 if xl > 0.0 else 1
        x_local = xl - cfg.bogie_offsets()[j]
        for side, sy in (("L", 1.0), ("R", -1.0)):
            ya = sy * cfg.primary_half_spacing
            springs.append(SpringDamper(f"primary longitudinal {l}{side}", bogies[j],
                                        (x_local, ya, -cfg.h3), ws, (0.0, ya, 0.0), forward,
                                        cfg.primary_longitudinal_stiffness,
                                        cfg.primary_longitudinal_damping))
    return springs


def _lim_gap_rows(bogie: RigidBody, plate: RigidBody, n_coords: int) -> np.ndarray:
    """G: (dz, slope_x, slope_y) of limenv.lim.gap_variables as rows over q."""
    iy, iroll, iyaw, iz, ipitch = bogie.coords
    G = np.zeros((3, n_coords))
    G[0, iz], G[0, plate.coords[3]] = 1.0, -1.0
    G[1, ipitch] = -1.0
    G[2, iroll], G[2, plate.coords[1]] = 1.0, -1.0
    return G


def build_car(cfg: VehicleConfig | None = None, load: str = "AW2",
              include_lim_stiffness: bool = False, tilt_gravity: bool = True) -> CarModel:
    """Assemble the 15-DOF LIM car of paper Sec. 2.1.2 / Table 1 for a load case.

    include_lim_stiffness adds the linearised attraction (negative spring between bogie and
    plate, limenv.lim.linear_stiffness) to K, K_uw, K_ww, for modal analysis 'with LIM'; the
    coupled solver uses the nonlinear force instead and builds the car without it.

    tilt_gravity adds the gravitational stiffness of the tilted bodies (``gravity_stiffness``:
    the preloads of the suspension and of the LIM attraction turning with the bodies they
    stand on); without it gravity is only the constant vertical loads.
    """
    cfg = VehicleConfig() if cfg is None else cfg
    v.one_of("load", load, ("AW0", "AW2"))
    tilt_gravity = check_flag("tilt_gravity", tilt_gravity)
    n_free, n_iface = 15, 16
    n = n_free + n_iface
    body, bogies, wheelsets, plates = _lim_car_bodies(cfg, load)
    springs = _lim_car_springs(cfg, body, bogies, wheelsets)
    gap_rows = [_lim_gap_rows(bogie, plate, n) for bogie, plate in zip(bogies, plates, strict=True)]
    asm = assemble([body, *bogies, *wheelsets, *plates], springs, n)
    if include_lim_stiffness:
        J = linear_stiffness(cfg.lim)
        asm_dyn = assemble([body, *bogies, *wheelsets, *plates], springs, n,
                           [CoordinateStiffness(f"lim {m}", G, J) for m, G in enumerate(gap_rows)])
    else:
        asm_dyn = asm

    g = cfg.gravity
    f0 = cfg.lim.design_force  # static attraction at the design gap, rated current
    gravity_u = np.zeros(n_free)
    gravity_w = np.zeros(n_iface)
    for rb in (body, *bogies):
        gravity_u[rb.coords[3]] -= rb.mass * g
    for ws in wheelsets:
        gravity_w[ws.coords[3] - n_free] -= ws.mass * g
    lim_u = np.zeros(n_free)
    lim_w = np.zeros(n_iface)
    for bogie, plate in zip(bogies, plates, strict=True):
        lim_u[bogie.coords[3]] -= f0  # attraction pulls the bogie down (docs/MODEL.md)
        lim_w[plate.coords[3] - n_free] += f0  # ... and the plate (deck) up
    if tilt_gravity:
        K_gravity = gravity_stiffness(asm, springs, n_free, gravity_u + lim_u,
                                      lim_attraction(bogies, plates, f0))
        asm_dyn = Assembly(M=asm_dyn.M, C=asm_dyn.C, K=asm_dyn.K + K_gravity)
    blocks = asm_dyn.partition(n_free)
    # static forces from the springs alone (K without the LIM tangent)
    f_static = _static_interface_forces(asm, n_free, gravity_u + lim_u, gravity_w + lim_w)
    f_gravity = _static_interface_forces(asm, n_free, gravity_u, gravity_w)

    ws_iface = np.array([[3 * l, 3 * l + 1, 3 * l + 2] for l in range(4)])
    B = cfg.contact_half_spacing
    loads = np.column_stack(split_wheel_loads(f_static[ws_iface[:, 2]], f_static[ws_iface[:, 1]], B))
    loads_g = np.column_stack(split_wheel_loads(f_gravity[ws_iface[:, 2]],
                                                f_gravity[ws_iface[:, 1]], B))

    iface_names, component, offset = [], [], []
    for l, xl in enumerate(cfg.axle_offsets()):
        for motion, comp in (("y", COMPONENT_LATERAL), ("roll", COMPONENT_ROLL),
                             ("z", COMPONENT_VERTICAL)):
            iface_names.append(f"wheelset {l} {motion}")
            component.append(comp)
            offset.append(xl)
    for m, xm in enumerate(cfg.bogie_offsets()):
        for motion, comp in (("z", COMPONENT_VERTICAL), ("roll", COMPONENT_ROLL)):
            iface_names.append(f"plate {m} {motion}")
            component.append(comp)
            offset.append(xm)

    actuator_cols, actuator_names = [], []
    up, left = (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)
    for j, (bogie, xj) in enumerate(zip(bogies, cfg.bogie_offsets(), strict=True)):
        # in parallel with the secondary springs; positive pushes the car body up / to +y
        for name, y_att, direction in (("left vertical", cfg.secondary_half_spacing, up),
                                       ("right vertical", -cfg.secondary_half_spacing, up),
                                       ("lateral", 0.0, left)):
            act = SpringDamper(f"actuator {j} {name}", body, (xj, y_att, -cfg.h1), bogie,
                               (0.0, y_att, cfg.h2), direction, 0.0, 0.0)
            actuator_cols.append(act.row(n)[:n_free])
            actuator_names.append(f"{BODY_NAMES[1 + j]} {name}")

    return CarModel(
        dof_names=tuple(f"{name} {motion}" for name in BODY_NAMES for motion in MOTIONS),
        f_static=f_static,
        iface_names=tuple(iface_names),
        iface_component=np.array(component, dtype=np.int64),
        iface_offset=np.array(offset),
        iface_irregular=np.array([True] * 12 + [False] * 4),
        motor_dofs=np.array([[rb.coords[3], rb.coords[1], rb.coords[4]] for rb in bogies]),
        motor_iface=np.array([[p.coords[3] - n_free, p.coords[1] - n_free] for p in plates]),
        motor_offset=cfg.bogie_offsets(),
        wheelset_iface=ws_iface,
        wheelset_offset=cfg.axle_offsets(),
        contact_half_spacing=B,
        actuator_B=np.column_stack(actuator_cols),
        actuator_names=tuple(actuator_names),
        static_wheel_loads=loads,
        static_wheel_loads_without_lim=loads_g,
        static_lim_force=np.full(2, f0),
        lim_params=cfg.lim.kernel_params(),
        mass=cfg.car_mass(load),
        length=cfg.length,
        gravity=g,
        load=load,
        includes_lim_stiffness=include_lim_stiffness,
        **blocks,
    )


def sprung_mass_car(mass: float, stiffness: float, damping: float = 0.0, gravity: float = 9.81,
                    length: float = 0.0) -> CarModel:
    """A sprung mass on one massless wheel (1 free DOF z, 1 vertical interface at x = 0).

    For the moving sprung-mass benchmark (Biggs; Yang and Yau 1997). No motors, no actuators;
    wheelset_iface marks the absent lateral and roll coordinates with -1.
    """
    mass = v.positive("mass", mass)
    stiffness = v.positive("stiffness", stiffness)
    damping = v.non_negative("damping", damping)
    gravity = v.positive("gravity", gravity)
    length = v.non_negative("length", length)
    sprung = RigidBody("sprung mass", mass, (0.0, 0.0, 0.0), (-1, -1, -1, 0, -1))
    wheel = RigidBody("wheel", 0.0, (0.0, 0.0, 0.0), (-1, -1, -1, 1, -1))
    spring = SpringDamper("suspension", sprung, (0.0, 0.0, 0.0), wheel, (0.0, 0.0, 0.0),
                          (0.0, 0.0, 1.0), stiffness, damping)
    asm = assemble([sprung, wheel], [spring], 2)
    f_static = _static_interface_forces(asm, 1, np.array([-mass * gravity]), np.zeros(1))
    loads = np.column_stack(split_wheel_loads(f_static, np.zeros(1), 1.0))
    return CarModel(
        dof_names=("sprung mass z",),
        f_static=f_static,
        iface_names=("wheel z",),
        iface_component=np.array([COMPONENT_VERTICAL], dtype=np.int64),
        iface_offset=np.zeros(1),
        iface_irregular=np.array([True]),
        motor_dofs=np.zeros((0, 3), dtype=np.int64),
        motor_iface=np.zeros((0, 2), dtype=np.int64),
        motor_offset=np.zeros(0),
        wheelset_iface=np.array([[-1, -1, 0]]),
        wheelset_offset=np.zeros(1),
        contact_half_spacing=VehicleConfig().contact_half_spacing,
        actuator_B=np.zeros((1, 0)),
        actuator_names=(),
        static_wheel_loads=loads,
        static_wheel_loads_without_lim=loads,
        static_lim_force=np.zeros(0),
        lim_params=np.zeros(0),
        mass=mass,
        length=length,
        gravity=gravity,
        load="",
        includes_lim_stiffness=False,
        **asm.partition(1),
    )
