"""The vehicle on a curve: quasi-static inputs of the alignment in the track-following frame.

Every body of a car (car body, bogies, wheelsets; on the elastic contacts also the rails and
the deck points under the wheels, and the reaction plates) is described in the track frame
at its own station ``x_b``: origin on the track centre line at rail level, x along the local
tangent, the plane rolled with the cant by ``phi(x) = -h(x) / (2 b0)``
(limenv.track.alignment). The car's DOF ``u`` and interface coordinates ``w`` are measured
in these frames, so that on straight track nothing changes. On a curve three things enter,
all as forcing of the existing equations (the car matrices are not changed):

1. Frame acceleration and gravity. The frame at ``x_b`` moves with the train at speed ``V``
   along the curve: its origin accelerates by ``V^2 kappa(x_b)`` towards +y, it turns at
   ``V kappa`` with the angular acceleration ``V^2 dkappa/dx`` (transitions), and gravity
   has the component ``-g phi`` along its y axis. Per body of mass ``m`` and yaw inertia
   ``J_z`` this is the lateral force ``-m (V^2 kappa + g phi) = -m a_nc`` at its centre of
   gravity (``a_nc = V^2 kappa - g h / (2 b0)``, the uncompensated acceleration) and the yaw
   moment ``-J_z V^2 dkappa/dx``: ``-M A`` with ``A`` the frames' accelerations per
   coordinate. The frame also rolls with ``phi(x_b)``: its roll rate is ``V phi'`` and its
   roll acceleration ``V^2 phi''`` (about its rail-level origin), which moves a point at the
   height ``z_b`` laterally by ``-z_b V^2 phi''`` and a point at ``y_b`` from the centre line
   up by ``y_b V^2 phi''`` (the second derivatives of the offsets ``T`` of item 2): ``A`` has
   ``V^2 phi''`` on the roll rows and these on the lateral and vertical ones. The cant is
   linear along its ramps, so ``phi''`` is zero on them and an impulse ``Delta(phi')
   delta(x - x_k)`` at each ramp end ``x_k`` (``_roll_curvature``).
2. The suspension between bodies at different stations. Relative to the frame at the car
   centre ``x_c``, the frame at ``x_b = x_c + s`` lies ``e = Y(x_b) - Y(x_c) - s psi(x_c)``
   to the side (the versine), is turned by ``psi(x_b) - psi(x_c)`` and rolled by
   ``phi(x_b) - phi(x_c)`` about its rail-level origin, which moves the centre of gravity of
   a body at the height ``z_b`` above the rail by ``-z_b (phi(x_b) - phi(x_c))`` and a body
   at ``y_b`` from the centre line (the rail masses under the wheels) up by
   ``y_b (phi(x_b) - phi(x_c))``. These
   offsets ``T`` of the coordinates strain the springs between bodies: the elastic and
   damping forces are ``-K (u + T) - C (u' + V dT/dx)``. The forcing is
   ``f = -M A - K T - V C dT/dx`` over the free and interface coordinates together; on the
   free rows it drives the car, on the interface rows it adds to the force on the track
   (a rigid motion of the whole car strains no spring, so the frame of reference drops out).
   The reaction plates have no lateral coordinate, yet their frame's offset moves them: with
   the gravitational stiffness it strains the LIM attraction's preload, through the column
   K lacks (``_add_absent_lateral_offsets``).
3. Kinematics of the creep contact (limenv.vehicle.guidance): the wheelset's yaw rate
   relative to the rails is its rate in the track frame plus ``V kappa``, which adds
   ``-b kappa`` to the left wheel's longitudinal creepage (``+b kappa`` to the right one's)
   and ``kappa`` to both spins; the lateral creepage uses the yaw relative to the local
   tangent, which the wheelset's coordinate already is.

The car-body accelerations in the outputs are in the track plane: the lateral ones are the
relative acceleration plus ``a_nc`` at the point's station (what an accelerometer fixed to
the floor of a car body that did not roll would read), and at the ramp ends the frame's
``-z V^2 phi''`` at the outputs' height ``z`` (the car body's centre of gravity), in the
car body's frame at the car centre, which the car body's DOF are measured in: the car
body's own forcing ``-m A`` then puts the opposite impulse into its relative acceleration,
and the sum, its acceleration in absolute terms, carries only the suspension's forces. A body
that rolls by ``phi_b`` on its suspension reads ``g phi_b`` more (the flexibility
coefficient's share).

On the rigid and Hertz contacts the wheelsets have no lateral DOF: they follow the track
centre line with no angle of attack, and the lateral wheel-rail force is the quasi-static
lateral balance of the wheelset (its own ``-m a_nc`` and the primary suspension's forces),
put on the flange-side wheel as on straight track. Only the creep contact has the
wheelsets' offset, angle of attack and flange contact.

What the curve leaves out (documented in docs/CURVES.md): the spring preloads turning with
the relative roll of the frames in transitions and gravity on the bodies' own roll relative
to the track (the gravitational stiffness of tilted bodies, a separate change of the car
matrices), the frame's quadratic terms (the centripetal ``(V phi')^2`` of its roll rate and
the Coriolis terms of the bodies' velocities in it), and any lateral part
of the LIM: its force law has none, the reaction plate follows the track in its frame, and
the motor's lateral offset over the plate (the bogie's lateral displacement plus the versine
``kappa l^2 / 8`` of the 2.4 m footprint, 4.8 mm at 150 m) changes no force in it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from limenv.track.alignment import Alignment

LATERAL, ROLL, YAW, VERTICAL = 1, 2, 3, 4
_MOTIONS = {"y": LATERAL, "roll": ROLL, "yaw": YAW, "z": VERTICAL}


@dataclass(frozen=True)
class CurveGrid:
    """The alignment and the grid of car-centre positions its table is sampled on."""

    alignment: Alignment
    x0: float  # first car-centre position [m]
    dx: float  # spacing [m]
    n: int  # points
    half_spacing: float  # b0, half the contact-point distance the cant is over [m]
    wheel_radius: float  # r0, axle height above the rail [m]

    @property
    def x(self) -> np.ndarray:
        return self.x0 + self.dx * np.arange(self.n)


def coordinate_frames(car, cfg, wheel_radius: float):
    """Per coordinate of the car (free DOF, then interface coordinates): its motion code
    (LATERAL, ROLL, YAW, VERTICAL, 0 for pitch), its body's station from the car centre [m],
    the height of its body's centre of gravity above the rail [m] and its lateral position
    (the rails under the wheels at +-B, every other body on the centre line) [m]. A reaction
    plate has the height of its bogie's centre of gravity, where the LIM attraction's
    element joins the two (limenv.vehicle.car.lim_attraction)."""
    names = list(car.dof_names) + list(car.iface_names)
    n_free = len(car.dof_names)
    axles, bogies = cfg.axle_offsets(), cfg.bogie_offsets()
    r0 = wheel_radius
    heights = {"car body": r0 + cfg.h3 + cfg.h2 + cfg.h1, "front bogie": r0 + cfg.h3,
               "rear bogie": r0 + cfg.h3, "plate 0": r0 + cfg.h3, "plate 1": r0 + cfg.h3}
    guided = car.creep is not None
    kind = np.zeros(len(names), dtype=np.int64)
    station = np.zeros(len(names))
    height = np.zeros(len(names))
    side = np.zeros(len(names))
    for i, name in enumerate(names):
        body, motion = name.rsplit(" ", 1)
        kind[i] = _MOTIONS.get(motion, 0)
        words = body.split()
        if body == "car body":
            x = 0.0
        elif body in ("front bogie", "rear bogie"):
            x = bogies[0 if body == "front bogie" else 1]
        elif words[0] in ("wheelset", "rail"):
            x = axles[int(words[1])]
            if words[0] == "rail":  # the rail mass under the left or right wheel
                side[i] = car.contact_half_spacing * (1.0 if words[2] == "left" else -1.0)
        elif words[0] == "plate":
            x = bogies[int(words[1])]
        else:
            raise ValueError(f"coordinate {name!r} of the car has no known body")
        station[i] = x
        if body in heights:
            height[i] = heights[body]
        elif words[0] == "wheelset":
            # the wheelset's own coordinates are at its axle; on creep contacts the
            # interface lateral coordinate is the rail head under it (limenv.vehicle.creep_car)
            height[i] = 0.0 if (guided and i >= n_free) else r0
    return kind, station, height, side


def frame_offsets(car, cfg, grid: CurveGrid, xc: np.ndarray):
    """The offsets ``T`` of each coordinate's track frame from the car centre's frame and
    their derivatives ``dT/dx`` (module docstring, item 2) at the car-centre positions
    ``xc`` (k,): two (k, n_free + n_iface) arrays, free coordinates first. A coordinate's
    physical displacement relative to the car centre's frame is ``u + T``: what a spring
    or a stroke sensor between two bodies sees."""
    a = grid.alignment
    b0 = grid.half_spacing
    kind, station, height, side = coordinate_frames(car, cfg, grid.wheel_radius)
    xc = np.asarray(xc, dtype=float)[:, None]
    xb = xc + station[None, :]
    s = station[None, :]
    kap_b, kap_c = a.curvature(xb), a.curvature(xc)
    psi_b, psi_c = a.heading(xb), a.heading(xc)
    phi_b, phi_c = -a.cant_at(xb) / (2 * b0), -a.cant_at(xc) / (2 * b0)
    dphi_b, dphi_c = -a.cant_slope(xb) / (2 * b0), -a.cant_slope(xc) / (2 * b0)
    lat, roll, yaw, vert = kind == LATERAL, kind == ROLL, kind == YAW, kind == VERTICAL
    T = np.zeros(xb.shape)
    dT = np.zeros(xb.shape)
    T[:, lat] = ((a.lateral(xb) - a.lateral(xc) - s * psi_c)
                 - height[None, :] * (phi_b - phi_c))[:, lat]
    dT[:, lat] = ((psi_b - psi_c - s * kap_c) - height[None, :] * (dphi_b - dphi_c))[:, lat]
    T[:, roll] = (phi_b - phi_c)[:, roll]
    dT[:, roll] = (dphi_b - dphi_c)[:, roll]
    T[:, vert] = (side[None, :] * (phi_b - phi_c))[:, vert]
    dT[:, vert] = (side[None, :] * (dphi_b - dphi_c))[:, vert]
    T[:, yaw] = (psi_b - psi_c)[:, yaw]
    dT[:, yaw] = (kap_b - kap_c)[:, yaw]
    return T, dT


def curve_forcing(car, cfg, grid: CurveGrid, speed: float, xc: np.ndarray, offsets=None):
    """Generalized forces ``f = -M A - K T - V C dT/dx`` (module docstring) of the curve at
    the car-centre positions ``xc`` (k,): (k, n_free + n_iface), free coordinates first.
    ``offsets``: ``frame_offsets`` at ``xc`` where the caller has them already."""
    a = grid.alignment
    g = car.gravity
    b0 = grid.half_spacing
    kind, station, height, side = coordinate_frames(car, cfg, grid.wheel_radius)
    T, dT = frame_offsets(car, cfg, grid, xc) if offsets is None else offsets
    xc = np.asarray(xc, dtype=float)[:, None]
    xb = xc + station[None, :]
    s = station[None, :]
    psi_c = a.heading(xc)
    kap_b = a.curvature(xb)
    phi_b, phi_c = -a.cant_at(xb) / (2 * b0), -a.cant_at(xc) / (2 * b0)
    lat, roll, yaw, vert = kind == LATERAL, kind == ROLL, kind == YAW, kind == VERTICAL
    A = np.zeros(xb.shape)
    ddphi_b = _roll_curvature(grid, xb)
    A[:, lat] = (speed ** 2 * (kap_b - height[None, :] * ddphi_b) + g * phi_b)[:, lat]
    A[:, roll] = (speed ** 2 * ddphi_b)[:, roll]
    A[:, vert] = (speed ** 2 * side[None, :] * ddphi_b)[:, vert]
    A[:, yaw] = (speed ** 2 * a.curvature_slope(xb))[:, yaw]
    K = np.block([[car.K, car.K_uw], [car.K_uw.T, car.K_ww]])
    C = np.block([[car.C, car.C_uw], [car.C_uw.T, car.C_ww]])
    nf, ni = car.n_free, car.n_iface
    M = np.block([[car.M, np.zeros((nf, ni))], [np.zeros((ni, nf)), car.M_ww]])
    f = -(A @ M.T) - T @ K.T - speed * (dT @ C.T)
    lateral_offset = ((a.lateral(xb) - a.lateral(xc) - s * psi_c)
                      - height[None, :] * (phi_b - phi_c))
    _add_absent_lateral_offsets(car, K, lat, lateral_offset, f)
    return f


def _roll_curvature(grid: CurveGrid, x) -> np.ndarray:
    """``phi''`` [1/m^2] of the track plane's roll ``phi = -h / (2 b0)`` at the stations ``x``,
    as its central second difference over the grid's spacing ``dx``.

    The cant is piecewise linear, so ``phi''`` is a sum of impulses ``Delta_k delta(x - x_k)``
    at the knots ``x_k`` (the ramp ends), ``Delta_k`` the jump of ``phi'`` there. The second
    difference ``(phi(x + dx) - 2 phi(x) + phi(x - dx)) / dx^2`` of a kink at ``x_k`` is the
    hat ``Delta_k max(0, 1 - |x - x_k| / dx) / dx``: zero along the ramps and on straight
    track, and at each knot a triangle of the impulse's area ``Delta_k`` centred on it. The
    step interpolates the table linearly between its grid points, and the linear
    interpolant of samples ``p_i`` on a grid of spacing ``dx`` has the area ``dx sum p_i``
    and the first moment ``dx sum p_i x_i``; for the hat's samples these are ``Delta_k`` and
    ``Delta_k x_k`` exactly, wherever the knot falls between the grid points (the hat's
    samples are the linear-interpolation weights of ``x_k``). So the forcing the step sees
    keeps the impulse's area, the change ``V Delta_k`` of the frame's roll rate, and its
    position, spread over two cells (``2 dx``, the table's own resolution) instead of being
    lost between samples or put on the nearest one. Knots closer than ``2 dx`` (a step in
    cant) sum their triangles. ``x`` may be any shape; the result has that shape."""
    a, dx = grid.alignment, grid.dx
    x = np.asarray(x, dtype=float)
    h2 = a.cant_at(x + dx) - 2.0 * a.cant_at(x) + a.cant_at(x - dx)
    return -h2 / (2.0 * grid.half_spacing * dx * dx)


def _add_absent_lateral_offsets(car, K, lat, lateral_offset, f):
    """The strain of the frame offsets of bodies without a lateral coordinate (the reaction
    plates: they follow the track, so their frame's lateral offset moves them too).

    Their lateral column of K is absent, but a lateral translation of the whole car strains
    nothing (elastic springs and preloads alike), so the column's entry in such a body's own
    rows is ``-sum_j K[i, y_j]`` over the lateral coordinates present: the body's frame
    offset ``e_i`` adds ``-K[i, y_i] e_i = (K t_lat)[i] e_i`` to its rows. Without the
    gravitational stiffness no element couples a plate to lateral motion (the term is
    zero); with it the LIM attraction's preload, turning with the plate, puts the moment
    ``F_0 (y_bogie - y_plate)`` on the plate, which the frame offset of the bogie alone
    would make a spurious ``F_0 e_bogie`` (1.7 kN m per plate at the 52 mm versine of a
    bogie on R = 300 m). f (k, n) is completed in place."""
    names = list(car.dof_names) + list(car.iface_names)
    has_lateral = {name.rsplit(" ", 1)[0] for name, is_lat in zip(names, lat, strict=True)
                   if is_lat}
    coupling = K[:, lat].sum(axis=1)
    for i, name in enumerate(names):
        if name.rsplit(" ", 1)[0] not in has_lateral and coupling[i] != 0.0:
            f[:, i] += coupling[i] * lateral_offset[:, i]


def uncompensated_acceleration(grid: CurveGrid, speed: float, gravity: float, x) -> np.ndarray:
    """``a_nc = V^2 kappa - g h / (2 b0)`` [m/s^2] at the stations ``x``, positive towards
    +y (the centre of a left-hand curve)."""
    a = grid.alignment
    return speed ** 2 * a.curvature(x) - gravity * a.cant_at(x) / (2.0 * grid.half_spacing)


def curve_table(car, cfg, grid: CurveGrid, speed: float, Khat_inv: np.ndarray, Q: np.ndarray,
                obs_rows: np.ndarray) -> np.ndarray:
    """The table the step interpolates at each car's centre (``limenv.sim.stages.curve``):
    per grid point the change of the condensed car ``Khat_inv f_u`` (n_free), of its force
    on the track ``f_w - Q Khat_inv f_u`` (n_iface), the curvature at each wheelset (n_ws),
    what the curve adds to each car-body acceleration output (n_obs: ``a_nc`` at the
    point's station on the lateral rows) and to each actuator's stroke (n_act: the frames'
    offsets ``B_act^T T``, so that the stroke is the suspension's deflection, not the
    difference of coordinates in different frames: on a steady curve the bogies' 52 mm
    versine at R = 300 m is no stroke)."""
    x = grid.x
    nf = car.n_free
    offsets = frame_offsets(car, cfg, grid, x)
    f = curve_forcing(car, cfg, grid, speed, x, offsets)
    du = f[:, :nf] @ Khat_inv.T
    dfc = f[:, nf:] - du @ Q.T
    axles = np.asarray(car.wheelset_offset, dtype=float)
    kappa = grid.alignment.curvature(x[:, None] + axles[None, :])
    obs = np.zeros((x.size, obs_rows.shape[0]))
    names = list(car.dof_names)
    if obs_rows.shape[0] and "car body y" in names:
        iy, iyaw = names.index("car body y"), names.index("car body yaw")
        height = coordinate_frames(car, cfg, grid.wheel_radius)[2]
        z = height[iy]  # the outputs' height: the car body's centre of gravity
        roll = -z * speed ** 2 * _roll_curvature(grid, x)
        for o in range(obs_rows.shape[0]):
            if obs_rows[o, iy] != 0.0:
                obs[:, o] = uncompensated_acceleration(grid, speed, car.gravity,
                                                       x + obs_rows[o, iyaw]) + roll
    strokes = offsets[0][:, :nf] @ car.actuator_B
    return np.ascontiguousarray(np.hstack([du, dfc, kappa, obs, strokes]))
