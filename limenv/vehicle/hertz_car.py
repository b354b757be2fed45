"""The LIM car on elastic wheel-rail contacts (``contact="hertz"``, limenv.vehicle.contact).

The rigid car (limenv.vehicle.car) prescribes each wheelset's vertical and roll motion
(paper Eq. 12). Here they are free DOF, and under each wheel a rail mass ``Mt`` rides on
the pad ``Kt, Ct`` to the deck point under the wheel, so the car has 31 free DOF:

- 0..14 the car body and bogies as in the rigid car;
- 15 + 2l, 16 + 2l: wheelset l's vertical and roll motion (Table 1 mass and roll inertia);
- 23 + 2l + s: the rail under wheel s (0 left, 1 right) of wheelset l.

The interface coordinates keep their order and meaning; the wheelsets' vertical and roll
coordinates are now the deck's motion under the wheelset (``w = G q``, no irregularity),
and the rail irregularity enters at the contact. The Hertz spring's tangent at the static
load, ``k_H0 = 1.5 P0 / delta0``, is part of the constant stiffness; the step iterates the
rest of the contact force (``limenv.sim.stages.contact``). Displacements are measured from
the static equilibrium, where each wheel is compressed by ``G P0^(2/3)``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from limenv.vehicle.assembly import Assembly, RigidBody, SpringDamper, assemble
from limenv.vehicle.car import (
    CarModel,
    _lim_car_bodies,
    _lim_car_springs,
    _static_interface_forces,
    build_car,
    check_flag,
    gravity_stiffness,
    lim_attraction,
    sway_and_yaw_modes,
)
from limenv.vehicle.config import VehicleConfig
from limenv.vehicle.contact import HertzContact

N_RIGID_FREE = 15
SIDES = (("left", 1.0), ("right", -1.0))


def build_hertz_car(cfg: VehicleConfig | None = None, load: str = "AW2",
                    contact: HertzContact | None = None, tilt_gravity: bool = True) -> CarModel:
    """The car of ``build_car`` with free wheelsets on Hertz contacts and a rail mass on a
    pad under each wheel (module docstring); ``tilt_gravity`` as in ``build_car``."""
    return elastic_car(cfg, load, contact, tilt_gravity=tilt_gravity)


def elastic_car(cfg: VehicleConfig | None, load: str, contact: HertzContact | None,
                guided=None, tilt_gravity: bool = True) -> CarModel:
    """``build_hertz_car``; with ``guided`` (a callable of limenv.vehicle.creep_car) the
    wheelsets' lateral and yaw motion are free DOF too, after the 15 + 4 n_ws of the Hertz
    car, and ``guided(body, bogies, wheelsets, decks, springs, n, n_free, static_loads)``
    adds their springs and returns the contact constants of the ``CarModel`` (and
    ``C_ground``, damping added to the free DOF's matrix)."""
    cfg = VehicleConfig() if cfg is None else cfg
    tilt_gravity = check_flag("tilt_gravity", tilt_gravity)
    contact = HertzContact() if contact is None else contact
    rigid = build_car(cfg, load, tilt_gravity=tilt_gravity)
    n_ws = len(rigid.wheelset_iface)
    n_free = N_RIGID_FREE + (6 if guided is not None else 4) * n_ws
    n_iface = rigid.n_iface
    n = n_free + n_iface
    body, bogies, _, _ = _lim_car_bodies(cfg, load)
    wheelsets, decks, rails = [], [], []
    for l in range(n_ws):
        iy, i_roll, i_z = (n_free + int(k) for k in rigid.wheelset_iface[l])
        z, roll = N_RIGID_FREE + 2 * l, N_RIGID_FREE + 2 * l + 1
        if guided is None:
            wheelsets.append(RigidBody(f"wheelset {l}", cfg.wheelset_mass,
                                       (cfg.wheelset_roll_inertia, 0.0, 0.0),
                                       (iy, roll, -1, z, -1)))
            decks.append(RigidBody(f"deck under wheelset {l}", 0.0, (0.0, 0.0, 0.0),
                                   (-1, i_roll, -1, i_z, -1)))
        else:  # a body of revolution: yaw inertia = roll inertia (limenv.vehicle.lateral)
            y, yaw = N_RIGID_FREE + 4 * n_ws + 2 * l, N_RIGID_FREE + 4 * n_ws + 2 * l + 1
            wheelsets.append(RigidBody(f"wheelset {l}", cfg.wheelset_mass,
                                       (cfg.wheelset_roll_inertia, 0.0,
                                        cfg.wheelset_roll_inertia), (y, roll, yaw, z, -1)))
            decks.append(RigidBody(f"deck under wheelset {l}", 0.0, (0.0, 0.0, 0.0),
                                   (iy, i_roll, -1, i_z, -1)))
        for s, (side, _) in enumerate(SIDES):
            rails.append(RigidBody(f"rail {l} {side}", contact.track_mass, (0.0, 0.0, 0.0),
                                   (-1, -1, -1, N_RIGID_FREE + 2 * n_ws + 2 * l + s, -1)))
    plates = [RigidBody(f"plate {m}", 0.0, (0.0, 0.0, 0.0),
                        (-1, n_free + int(pi[1]), -1, n_free + int(pi[0]), -1))
              for m, pi in enumerate(rigid.motor_iface)]
    up = (0.0, 0.0, 1.0)
    B = cfg.contact_half_spacing
    P0 = np.asarray(rigid.static_wheel_loads, dtype=float)
    k_h0 = contact.tangent_stiffness(P0)
    springs = _lim_car_springs(cfg, body, bogies, wheelsets)
    suspension = list(springs)  # the preloaded springs of gravity_stiffness
    contacts = []
    for l in range(n_ws):
        for s, (side, sy) in enumerate(SIDES):
            rail = rails[2 * l + s]
            springs.append(SpringDamper(f"rail pad {l} {side}", rail, (0.0, 0.0, 0.0), decks[l],
                                        (0.0, sy * B, 0.0), up, contact.track_stiffness,
                                        contact.track_damping))
            hertz = SpringDamper(f"hertz tangent {l} {side}", wheelsets[l], (0.0, sy * B, 0.0),
                                 rail, (0.0, 0.0, 0.0), up, float(k_h0[l, s]), 0.0)
            springs.append(hertz)
            contacts.append(hertz.row(n)[:n_free])
    guidance = {}
    if guided is not None:
        guidance = guided(body, bogies, wheelsets, decks, springs, n, n_free,
                          np.asarray(rigid.static_wheel_loads, dtype=float))
    asm = assemble([body, *bogies, *wheelsets, *decks, *rails, *plates], springs, n)
    if guided is not None:
        asm.C[:n_free, :n_free] += guidance.pop("C_ground")

    g = cfg.gravity
    gravity_u = np.zeros(n_free)
    for rb in (body, *bogies, *wheelsets):
        gravity_u[rb.coords[3]] -= rb.mass * g
    lim_u = np.zeros(n_free)
    lim_w = np.zeros(n_iface)
    for bogie, plate in zip(bogies, plates, strict=True):
        lim_u[bogie.coords[3]] -= cfg.lim.design_force
        lim_w[plate.coords[3] - n_free] += cfg.lim.design_force
    free_modes = None
    if guided is not None:  # the contact holds the wheelsets laterally only in motion
        placed = [(body, 0.0), *zip(bogies, cfg.bogie_offsets(), strict=True),
                  *zip(wheelsets, cfg.axle_offsets(), strict=True)]
        free_modes = sway_and_yaw_modes(placed, n_free)
    f_static = _static_interface_forces(asm, n_free, gravity_u + lim_u, lim_w, free_modes)
    if tilt_gravity:
        asm = Assembly(M=asm.M, C=asm.C,
                       K=asm.K + gravity_stiffness(asm, suspension, n_free, gravity_u + lim_u,
                                                   lim_attraction(bogies, plates,
                                                                  cfg.lim.design_force),
                                                   free_modes))

    extra = [f"wheelset {l} {m}" for l in range(n_ws) for m in ("z", "roll")]
    extra += [f"rail {l} {side} z" for l in range(n_ws) for side, _ in SIDES]
    if guided is not None:
        extra += [f"wheelset {l} {m}" for l in range(n_ws) for m in ("y", "yaw")]
    act = np.zeros((n_free, rigid.actuator_B.shape[1]))
    act[:N_RIGID_FREE] = rigid.actuator_B
    irregular = np.asarray(rigid.iface_irregular).copy()
    irregular[rigid.wheelset_iface[:, 1:].ravel()] = False  # the irregularity acts at the contact
    return dataclasses.replace(
        rigid, dof_names=rigid.dof_names + tuple(extra), f_static=f_static,
        iface_irregular=irregular, actuator_B=act,
        contact_rows=np.asarray(contacts), contact=contact, **asm.partition(n_free),
        **guidance)
