"""The LIM car on creep contacts (``contact="creep"``): the Hertz car with guided wheelsets.

Everything of ``limenv.vehicle.hertz_car`` plus, per wheelset ``l``, its lateral and yaw
motion as free DOF (``31 + 2l``, ``32 + 2l`` for the 4-wheelset car: 39 free DOF), the
primary and secondary longitudinal springs of ``limenv.vehicle.lateral.lateral_car`` (their
stiffness assumed, ``VehicleConfig``), and the tangential contact of
``limenv.vehicle.guidance``: rolling-radius difference, contact angles, Kalker's creep forces
with Shen-Hedrick-Elkins saturation, gravitational stiffness and the flange.

Kinematics. The wheelset's lateral coordinate of the rigid car stays an interface
coordinate and keeps the track's lateral motion there (deck lateral at the rail head plus
the alignment irregularity, paper Eq. 12); the wheelset's own lateral motion is measured at
its contacts (``y_w + r0 phi_w``, the contact points ``r0`` below the axle), so the contact
force acts at the rail head: on the deck through that interface coordinate, on the wheelset
with the roll moment it has there. Relative to the track: ``y = y_w + r0 phi_w - w_y`` and
``psi = psi_w - dr_y/dx - dY/dx`` (the track's yaw from the alignment and the deck's lateral
bending); the wheelset's yaw rate is its absolute one (the rails' yaw rate is neglected).

The creep damping is large (``2 f22 / V`` laterally): its linear part at the static loads,
``c_y = (f22_L + f22_R) / V`` between the contact points and the rail head and
``c_psi = (b^2 (f11_L + f11_R) + f33_L + f33_R) / V`` on the yaw, is in the constant
(symmetric) car matrices, so the step stays implicit in it; the rest of the contact force,
``E = F(y, psi, y', psi') + c (y', psi')`` with the normal loads of the Hertz contacts, is
iterated in the step (``limenv.sim.stages.creep``). The matrices therefore depend on the
speed: the car is built for one.
"""

from __future__ import annotations

import numpy as np

from limenv import validation as v
from limenv.vehicle.assembly import SpringDamper
from limenv.vehicle.car import CarModel, _longitudinal_springs
from limenv.vehicle.config import VehicleConfig
from limenv.vehicle.contact import HertzContact
from limenv.vehicle.guidance import CreepContact, guidance_model, tangent_guidance
from limenv.vehicle.hertz_car import elastic_car

LEFT = (0.0, 1.0, 0.0)


def build_creep_car(cfg: VehicleConfig | None = None, load: str = "AW2",
                    contact: HertzContact | None = None, creep: CreepContact | None = None,
                    speed: float = 20.0, dt: float = 1e-3,
                    tilt_gravity: bool = True) -> CarModel:
    """The Hertz car with guided wheelsets on creep contacts at ``speed`` [m/s], for the
    step ``dt`` [s] (module docstring); ``tilt_gravity`` as in ``limenv.vehicle.build_car``."""
    cfg = VehicleConfig() if cfg is None else cfg
    contact = HertzContact() if contact is None else contact
    creep = CreepContact() if creep is None else creep
    if not isinstance(creep, CreepContact):
        raise TypeError(f"creep must be a CreepContact, got {type(creep).__name__}")
    speed = v.positive("speed", speed)
    dt = v.positive("dt", dt)
    if creep.half_spacing != cfg.contact_half_spacing:
        raise ValueError(f"creep.half_spacing ({creep.half_spacing:g} m) must equal "
                         f"vehicle.contact_half_spacing ({cfg.contact_half_spacing:g} m): the "
                         "vertical contact, the roll, the cross-level and creep share one "
                         "contact geometry")
    r0 = contact.wheel_radius

    def guided(body, bogies, wheelsets, decks, springs, n, n_free, static):
        springs += _longitudinal_springs(cfg, body, bogies, wheelsets)
        model = guidance_model(creep, r0, static)
        f = model.coefficients  # (n_ws, 2, 4)
        b = creep.half_spacing
        c_y = (f[:, 0, 1] + f[:, 1, 1]) / speed
        c_psi = (b * b * (f[:, 0, 0] + f[:, 1, 0]) + f[:, 0, 3] + f[:, 1, 3]) / speed
        rows = []
        C_ground = np.zeros((n_free, n_free))
        for l, (ws, deck) in enumerate(zip(wheelsets, decks, strict=True)):
            damper = SpringDamper(f"creep lateral {l}", ws, (0.0, 0.0, -r0), deck,
                                  (0.0, 0.0, 0.0), LEFT, 0.0, float(c_y[l]))
            springs.append(damper)
            row = damper.row(n)
            yaw = np.zeros(n_free)
            yaw[ws.coords[2]] = 1.0
            C_ground[ws.coords[2], ws.coords[2]] = c_psi[l]
            rows += [row[:n_free], yaw]
        # d E / d(y, psi) of the full law's tangent at the centred state (the static spin
        # creepage already saturates it a little) with y' = a1 y (Newmark): the step's
        # quasi-Newton update of E (limenv.sim.stages.creep)
        a1 = 2.0 / dt
        jac = []
        for l in range(len(wheelsets)):
            C_t, K_t = tangent_guidance(model, speed, l)
            jac.append(-K_t - a1 * (C_t - np.diag([c_y[l], c_psi[l]])))
        return {"creep_rows": np.asarray(rows), "creep": creep, "creep_coefficients": f,
                "creep_damping": np.column_stack([c_y, c_psi]), "creep_speed": speed,
                "creep_jacobian": np.asarray(jac), "C_ground": C_ground}

    return elastic_car(cfg, load, contact, guided, tilt_gravity=tilt_gravity)



def rigid_track_lateral_model(car: CarModel, cfg: VehicleConfig | None = None,
                              lim: bool = True):
    """The creep car on rigid straight track (interface coordinates fixed) as a
    ``limenv.vehicle.lateral.LateralModel`` of all its free DOF, for the eigenvalue analysis
    of ``limenv.vehicle.lateral``: the suspension and Hertz matrices without the creep
    damping (the guidance tangent replaces it there), ``W`` the creep rows, and with
    ``lim`` the linearised LIM attraction of ``cfg.lim`` on each bogie
    (limenv.lim.linear_stiffness; the plate on the rigid track)."""
    from limenv.lim import linear_stiffness
    from limenv.vehicle.lateral import LateralModel

    if car.creep is None:
        raise ValueError("rigid_track_lateral_model needs a car of build_creep_car")
    W = np.asarray(car.creep_rows, dtype=float)
    C = car.C - W.T @ np.diag(np.asarray(car.creep_damping).ravel()) @ W
    K = car.K.copy()
    if lim and len(car.motor_dofs):
        J = linear_stiffness((VehicleConfig() if cfg is None else cfg).lim)
        for z, roll, pitch in np.asarray(car.motor_dofs):
            G = np.zeros((3, car.n_free))
            G[0, z], G[1, pitch], G[2, roll] = 1.0, -1.0, 1.0
            K += G.T @ J @ G
    c = np.ascontiguousarray
    return LateralModel(dof_names=car.dof_names, M=c(car.M), C=c(C), K=c(K), W=c(W),
                        wheel_loads=np.asarray(car.static_wheel_loads, dtype=float))
