"""Slow, obviously correct reference twin of the coupled step.

Every step assembles the full coupled mass, damping and stiffness matrices of all cars'
free DOF and the bridge modal coordinates (paper Eq. 13 after substituting Eq. 12) and
solves them densely with Newmark average acceleration. The LIM force is iterated in the
same fixed-point way as the compiled kernel, so both solve the same discrete problem.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from creep_twin import naive_wheelset_guidance


def shapes_at(bridge_coef, elem_len, bridge_len, x):
    """(3 components, 3 derivatives, n) track-line shapes at x; zero off the bridge."""
    n_elem, _, _, n = bridge_coef.shape  # (element, component, power, mode)
    out = np.zeros((3, 3, n))
    if not (0.0 <= x <= bridge_len):
        return out
    k = min(max(int(x / elem_len), 0), n_elem - 1)
    s = x - k * elem_len
    c = bridge_coef[k]
    out[:, 0] = c[:, 0] + c[:, 1] * s + c[:, 2] * s**2 + c[:, 3] * s**3
    out[:, 1] = c[:, 1] + 2 * c[:, 2] * s + 3 * c[:, 3] * s**2
    out[:, 2] = 2 * c[:, 2] + 6 * c[:, 3] * s
    return out


def irregularity_at(table, x0, dx, x, comp, v):
    """Same interpolation as the kernel, written out with numpy."""
    n = table.shape[0]
    p = (x - x0) / dx
    i = int(np.floor(p))
    if i < 0:
        i, p = 0, 0.0
    if i > n - 2:
        i, p = n - 2, float(n - 1)
    s = p - i
    h = np.array([2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2])
    f = table[i:i + 2, comp]
    val = h @ np.array([f[0, 0], dx * f[0, 1], f[1, 0], dx * f[1, 1]])
    slope = h @ np.array([f[0, 1], dx * f[0, 2], f[1, 1], dx * f[1, 2]])
    curv = (1 - s) * f[0, 2] + s * f[1, 2]
    return np.array([val, v * slope, v * v * curv])


def plate_at(m, b, x, col):
    """Column ``col`` of passage ``b``'s plate table at ``x``, linear (np.interp)."""
    grid = m.irr_x0[b] + m.irr_dx * np.arange(m.plate.shape[1])
    return float(np.interp(x, grid, m.plate[b, :, col]))


def naive_plate_clearance(m, b, xf, u1, w1, gq, rslope):
    """(gap_min (n_cars, nm), collide): the gap over the plate's shape at the stations."""
    n_cars, nm = m.car_off.shape[0], m.motor_dofs.shape[0]
    gap_min = np.zeros((n_cars, nm))
    for c in range(n_cars):
        for k in range(nm):
            iz, ir, ip = m.motor_dofs[k]
            pz, pr = m.motor_iface[k]
            x = xf + m.car_off[c] + m.iface_off[pz]
            xi = m.plate_xi
            plane = plate_at(m, b, x, 0) + plate_at(m, b, x, 1) * xi
            profile = np.array([plate_at(m, b, x + e, 3) for e in xi])
            roll = np.array([plate_at(m, b, x + e, 4) for e in xi])
            deck_roll = w1[c, pr] - plate_at(m, b, x, 2)
            gap = (m.lim_z0 + u1[c, iz] - w1[c, pz]
                   - (u1[c, ip] + gq[c, pz, 1] + rslope[c, pz]) * xi - (profile - plane)
                   - np.abs(u1[c, ir] - deck_roll - roll) * m.lim_half_wid)
            gap_min[c, k] = gap.min()
    return gap_min, bool((gap_min <= m.min_clearance).any())


def naive_track_plane(m, b, xf, w1, out):
    """The wheel outputs of ``out`` with the lateral forces in the plane of the rails
    (``Scenario.tilt_gravity``): Q - theta P, theta the deck's roll plus the cross-level;
    without guided wheelsets each wheelset's H stays on its flange-side wheel."""
    n_cars = m.car_off.shape[0]
    P = out["wheel_load"]
    H = out["lateral_force"].copy()
    Q = out["wheel_lateral_force"].copy()
    for c in range(n_cars):
        for w, (_, k, _) in enumerate(m.ws_iface):
            theta = w1[c, k]
            if not m.iface_irr[k]:
                theta += irregularity_at(m.irr[b], m.irr_x0[b], m.irr_dx,
                                         xf + m.car_off[c] + m.iface_off[k], 1, 1.0)[0]
            H[c, w] -= theta * P[c, w].sum()
            Q[c, w] -= theta * P[c, w]
    if np.size(out.get("wheelset_y", ())) == 0:  # no wheel forces of their own: H on the
        # flange-side wheel
        Q = np.stack([np.where(H >= 0.0, H, 0.0), np.where(H < 0.0, H, 0.0)], axis=-1)
    flange = np.where(H >= 0.0, P[..., 0], P[..., 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        out["qp_flange"] = np.where(flange > 0.0, np.abs(H) / flange, np.inf)
        out["qp_prop"] = np.where(P.sum(-1) > 0.0, np.abs(H) / P.sum(-1), np.inf)
        out["qp_wheel"] = np.where(P > 0.0, np.abs(Q) / P, np.inf).max(axis=-1)
    out["lateral_force"], out["wheel_lateral_force"] = H, Q


# the contact tuples' fields under the names the twins use (hertz: ct_, creep guidance: cr_)
CONTACT_NAMES = {
    "shared": {"G": "ct_G", "tol": "ct_tol", "dofs": "ct_dofs", "table": "cr_table", "y0": "cr_y0", "dy": "cr_dy",
               "r0": "cr_r0", "b": "cr_b", "mu": "cr_mu", "clear": "cr_clear", "kf": "cr_kf"},
    "passage": {"rows": "ct_rows", "KB": "ct_KB", "QKB": "ct_QKB", "S": "ct_S", "P0": "ct_P0",
                "kH": "ct_kH", "d0": "ct_d0", "g_rows": "cr_rows", "cols": "cr_cols",
                "vals": "cr_vals", "g_KB": "cr_KB", "g_QKB": "cr_QKB", "coef": "cr_coef",
                "damp": "cr_damp", "J": "cr_J", "g_S": "cr_S"},
}


def model_view(batch) -> SimpleNamespace:
    """The kernel model of a ``BatchSimulator`` as one namespace: the fields of its
    ``SharedModel`` and its ``PassageModel`` (leading ``B``) side by side, the contact's
    fields among them (``CONTACT_NAMES``; empty contact rows where the contact has none)."""
    B = batch.passages.speed.shape[0]
    nf = batch.passages.M.shape[2]
    empty = {"ct_rows": np.zeros((B, 0, nf)), "ct_P0": np.zeros((B, 0, 2)),
             "ct_kH": np.zeros((B, 0, 2)), "ct_d0": np.zeros((B, 0, 2)), "ct_G": 1.0,
             "cr_rows": np.zeros((B, 0, nf)), "ct_tol": 0.0}
    shared = {CONTACT_NAMES["shared"][k]: val for k, val in batch.contact_shared._asdict().items()}
    passage = {CONTACT_NAMES["passage"][k]: val
               for k, val in batch.contact_passages._asdict().items()}
    fields = {**batch.shared._asdict(), **batch.passages._asdict(), **empty, **shared, **passage}
    fields["contact_name"] = batch.contact.name
    return SimpleNamespace(**fields)


def _frame_offset(alignment, x0, x):
    """Lateral offset [m] and heading [rad] of the track frame at the station ``x`` relative
    to the frame at ``x0``, in the linear (small relative angle) kinematics of the model:
    heading int_x0^x kappa, offset int_x0^x (x - t) kappa(t) dt (the double integral of the
    curvature by Cauchy's formula), both by adaptive quadrature of the curvature alone."""
    from scipy.integrate import quad

    inside = [k for k in alignment.x if min(x0, x) < k < max(x0, x)]
    opts = dict(points=inside or None, epsabs=1e-14, epsrel=1e-13, limit=200)
    heading = quad(lambda t: float(alignment.curvature(t)), x0, x, **opts)[0]
    offset = quad(lambda t: (x - t) * float(alignment.curvature(t)), x0, x, **opts)[0]
    return offset, heading


def _twin_coordinates(car, cfg, r0):
    """Per car coordinate (free, then interface): (motion, station, height, lateral
    position) read from its name: the dense twin's own map of the car's bodies."""
    out = []
    guided = car.creep is not None
    for i, name in enumerate(list(car.dof_names) + list(car.iface_names)):
        words = name.split()
        motion = words[-1]
        if words[0] == "car":
            x, z, y = 0.0, r0 + cfg.h3 + cfg.h2 + cfg.h1, 0.0
        elif words[1] == "bogie":
            x, z, y = cfg.bogie_offsets()[0 if words[0] == "front" else 1], r0 + cfg.h3, 0.0
        elif words[0] == "plate":
            x, z, y = cfg.bogie_offsets()[int(words[1])], 0.0, 0.0
        elif words[0] == "rail":
            x, z = cfg.axle_offsets()[int(words[1])], 0.0
            y = car.contact_half_spacing * (1 if words[2] == "left" else -1)
        else:  # a wheelset; its interface lateral coordinate on creep contacts: the rail head
            x, y = cfg.axle_offsets()[int(words[1])], 0.0
            z = 0.0 if guided and i >= car.n_free else r0
        out.append((motion, x, z, y))
    return out


def _roll_impulses(grid, xc, s):
    """phi'' [1/m^2] of the body at the station ``s`` from the car centre ``xc``, as the step
    sees it: the cant's kinks are impulses Delta_k delta(x - x_k) of phi = -h / (2 b0), each
    Delta_k the jump of the cant's slope at the knot x_k (from the knots' own values) over
    -2 b0; projected on the hat functions of the table's grid in the car-centre position
    (points x_i, spacing dx: the point's weight is the integral of its hat against the
    impulse, over dx), and interpolated linearly between the two points around ``xc``."""
    a, dx = grid.alignment, grid.dx
    slope = np.diff(a.cant) / np.diff(a.x)
    jumps = -(slope[1:] - slope[:-1]) / (2 * grid.half_spacing)
    knots = a.x[1:-1]
    i = int(np.clip((xc - grid.x0) // dx, 0, grid.n - 2))
    w = (xc - (grid.x0 + i * dx)) / dx

    def projected(xi):
        hat = np.maximum(0.0, 1.0 - np.abs(xi + s - knots) / dx)
        return float(np.sum(jumps * hat)) / dx

    return ((1.0 - w) * projected(grid.x0 + i * dx)
            + w * projected(grid.x0 + (i + 1) * dx))


def naive_curve_forcing(car, cfg, grid, v, xc):
    """The curve's generalized forces on one car with its centre at ``xc`` (limenv.sim.curve's
    definition, f = -M A - K T - C T', evaluated independently): T the offsets of the
    bodies' track frames from the car centre's frame by quadrature of the curvature
    (``_frame_offset``), T' by central differences in ``xc``, A the frames' accelerations
    with gravity in the canted plane and the frames' roll acceleration at the ramp ends
    (``_roll_impulses``)."""
    a, b0, g = grid.alignment, grid.half_spacing, car.gravity
    coords = _twin_coordinates(car, cfg, grid.wheel_radius)

    def offsets(x0):
        phi0 = -a.cant_at(x0) / (2 * b0)
        T = np.zeros(len(coords))
        frames = {x: _frame_offset(a, x0, x0 + x) for x in {c[1] for c in coords}}
        for i, (motion, x, z, y) in enumerate(coords):
            dphi = -a.cant_at(x0 + x) / (2 * b0) - phi0
            lateral, heading = frames[x]
            T[i] = {"y": lateral - z * dphi, "roll": dphi, "yaw": heading,
                    "z": y * dphi}.get(motion, 0.0)
        return T

    h = 1e-3
    T = offsets(xc)
    dT = (offsets(xc + h) - offsets(xc - h)) / (2 * h)
    A = np.zeros(len(coords))
    for i, (motion, x, z, y) in enumerate(coords):
        xb = xc + x
        roll_acc = v * v * _roll_impulses(grid, xc, x)
        if motion == "y":
            A[i] = v * v * a.curvature(xb) - g * a.cant_at(xb) / (2 * b0) - z * roll_acc
        elif motion == "roll":
            A[i] = roll_acc
        elif motion == "z":
            A[i] = y * roll_acc
        elif motion == "yaw":
            A[i] = v * v * (a.curvature(xb + h) - a.curvature(xb - h)) / (2 * h)
    nf, ni = car.n_free, car.n_iface
    K = np.block([[car.K, car.K_uw], [car.K_uw.T, car.K_ww]])
    C = np.block([[car.C, car.C_uw], [car.C_uw.T, car.C_ww]])
    M = np.block([[car.M, np.zeros((nf, ni))], [np.zeros((ni, nf)), car.M_ww]])
    f = -M @ A - K @ T - v * C @ dT
    # a reaction plate has no lateral coordinate, yet it lies in its bogie's frame: the LIM
    # attraction's preload couples its roll to the bogie's lateral displacement relative to
    # it, so the frame's offset (the bogie's T, the element joining the two at the bogie's
    # centre of gravity) strains nothing there
    names = list(car.dof_names) + list(car.iface_names)
    for m, (_, roll) in enumerate(car.motor_iface):
        bogie_y = names.index(("front", "rear")[m] + " bogie y")
        f[nf + roll] += K[nf + roll, bogie_y] * T[bogie_y]
    return f


class DenseTwin:
    """Reference integrator for simulation 0 of a ``BatchSimulator`` (same inputs)."""

    def __init__(self, batch):
        m = model_view(batch)
        self.m = m
        self.curve = batch.curve  # the alignment (None on straight track)
        self.vehicle = batch.scenarios[0].vehicle
        self.car = batch.car  # the car's own matrices, not the kernel's condensed ones
        self.n_cars = batch.scenarios[0].n_cars
        self.nf = m.M.shape[1]
        self.ni = m.iface_comp.shape[0]
        self.n = m.diag_a.shape[0]
        self.N = self.n_cars * self.nf + self.n
        self.X = np.zeros(self.N)
        self.Xd = np.zeros(self.N)
        self.Xdd = np.zeros(self.N)
        self.t = 0.0
        nm = m.motor_dofs.shape[0]
        self.lim_u = np.zeros((self.n_cars, nm, 3))
        self.lim_w = np.zeros((self.n_cars, nm, 2))
        self.lim_w[..., 0] = m.lim_f0
        self.omega2 = m.diag_a - m.a0 - m.a1 * m.cdamp
        # elastic contacts: the force beyond the Hertz tangent of each wheel, by plain
        # fixed-point iteration (the kernel takes Newton steps)
        self.nc = m.ct_rows.shape[1]
        self.ct_f = np.zeros((self.n_cars, self.nc))
        self.ct_P = np.zeros((self.n_cars, self.nc))
        # creep contacts: the guidance force beyond the linear creep damping, plain fixed point
        self.ncr = m.cr_rows.shape[1]
        self.cr_f = np.zeros((self.n_cars, self.ncr))
        self.cr_Q = np.zeros((self.n_cars, self.ncr))


    def _interface(self, x_front):
        """G (n_cars, ni, 3 derivs, n) and r (n_cars, ni, 3) at the given train position."""
        m = self.m
        v = m.speed[0]
        G = np.zeros((self.n_cars, self.ni, 3, self.n))
        r = np.zeros((self.n_cars, self.ni, 3))
        for c in range(self.n_cars):
            for k in range(self.ni):
                x = x_front + m.car_off[c] + m.iface_off[k]
                comp = m.iface_comp[k]
                G[c, k] = shapes_at(m.shape, m.elem_len, m.bridge_len, x)[comp]
                if m.iface_irr[k] == 2:  # the plate: its plane, the slope as r' / v
                    r[c, k] = ((plate_at(m, 0, x, 0), v * plate_at(m, 0, x, 1), 0.0)
                               if comp == 2 else (plate_at(m, 0, x, 2), 0.0, 0.0))
                elif m.iface_irr[k]:
                    r[c, k] = irregularity_at(m.irr[0], m.irr_x0[0], m.irr_dx, x, comp, v)
        return G, r

    def step(self, currents, act_force):
        m = self.m
        b = 0
        v = m.speed[b]
        nf, n, N = self.nf, self.n, self.N
        t1 = self.t + m.dt
        G, r = self._interface(m.x_front0[b] + v * t1)
        Mf = np.zeros((N, N))
        Cf = np.zeros((N, N))
        Kf = np.zeros((N, N))
        F0 = np.zeros(N)
        qs = slice(self.n_cars * nf, N)
        Mf[qs, qs] = np.eye(n)
        Cf[qs, qs] = np.diag(m.cdamp)
        Kf[qs, qs] = np.diag(self.omega2)
        car = self.car
        Mww, Cww, Kww = car.M_ww, car.C_ww, car.K_ww
        for c in range(self.n_cars):
            us = slice(c * nf, (c + 1) * nf)
            g0, g1, g2 = G[c, :, 0], G[c, :, 1], G[c, :, 2]
            Mf[us, us] = car.M
            Cf[us, us] = car.C
            Kf[us, us] = car.K
            # vehicle rows: K_uw w + C_uw w' with w = G q + r, w' = G q' + v G' q + r'
            Cf[us, qs] += car.C_uw @ g0
            Kf[us, qs] += car.K_uw @ g0 + v * car.C_uw @ g1
            F0[us] += -car.K_uw @ r[c, :, 0] - car.C_uw @ r[c, :, 1]
            F0[us] += car.actuator_B @ act_force[c]
            # bridge rows: q'' + C q' + K q = G^T f, f = f_static - K_wu u - C_wu u'
            #   - K_ww w - C_ww w' - M_ww w''
            Kf[qs, us] += g0.T @ car.K_uw.T
            Cf[qs, us] += g0.T @ car.C_uw.T
            Mf[qs, qs] += g0.T @ Mww @ g0
            Cf[qs, qs] += g0.T @ Cww @ g0 + 2 * v * g0.T @ Mww @ g1
            Kf[qs, qs] += g0.T @ Kww @ g0 + v * g0.T @ Cww @ g1 + v * v * g0.T @ Mww @ g2
            F0[qs] += g0.T @ (car.f_static - Kww @ r[c, :, 0] - Cww @ r[c, :, 1]
                              - Mww @ r[c, :, 2])
            if self.curve is not None:  # on the car's free rows, and its force on the track
                xc = m.x_front0[b] + v * t1 + m.car_off[c]
                f = naive_curve_forcing(car, self.vehicle, self.curve, v, xc)
                F0[us] += f[:nf]
                F0[qs] += g0.T @ f[nf:]
        a0, a1, a2 = m.a0, m.a1, m.a2
        Keff = Kf + a0 * Mf + a1 * Cf
        hist = Mf @ (a0 * self.X + a2 * self.Xd + self.Xdd) + Cf @ (a1 * self.X + self.Xd)
        nm = m.motor_dofs.shape[0]
        rc = naive_contact_input(m, b, self.n_cars, m.x_front0[b] + v * t1)
        rows = m.ct_rows[b]
        P0 = m.ct_P0[b].ravel()
        for _ in range(m.lim_maxit if self.nc == 0 else 1000):
            F = F0 + hist
            for c in range(self.n_cars):
                F[c * nf:(c + 1) * nf] += rows.T @ self.ct_f[c]
                if self.ncr:  # on the car through the rows, reversed on the deck's y
                    F[c * nf:(c + 1) * nf] += m.cr_rows[b].T @ self.cr_f[c]
                    for w in range(self.ncr // 2):
                        F[qs] -= G[c, m.ws_iface[w, 0], 0] * self.cr_f[c, 2 * w]
                for k in range(nm):
                    F[c * nf + m.motor_dofs[k]] += self.lim_u[c, k]
                    pz, pr = m.motor_iface[k]
                    F[qs] += G[c, pz, 0] * (self.lim_w[c, k, 0] - m.lim_f0)
                    F[qs] += G[c, pr, 0] * self.lim_w[c, k, 1]
            X1 = np.linalg.solve(Keff, F)
            change = 0.0
            q1 = X1[qs]
            for c in range(self.n_cars):
                u = X1[c * nf:(c + 1) * nf]
                w = G[c, :, 0] @ q1 + r[c, :, 0]
                for k in range(nm):
                    iz, ir, ip = m.motor_dofs[k]
                    pz, pr = m.motor_iface[k]
                    cf = currents[c * nm + k]
                    plate_slope = G[c, pz, 1] @ q1 + r[c, pz, 1] / v
                    F_, My, Mx = naive_lim_force(m.lim_params, u[iz] - w[pz],
                                                 -u[ip] - plate_slope, u[ir] - w[pr], cf * cf)
                    new_u = np.array([-(F_ - m.lim_f0), -Mx, My])
                    d = max(abs(new_u[0] - self.lim_u[c, k, 0]),
                            abs(new_u[1] - self.lim_u[c, k, 1]) / m.lim_half_wid,
                            abs(new_u[2] - self.lim_u[c, k, 2]) / m.lim_half_len)
                    change = max(change, d)
                    self.lim_u[c, k] = new_u
                    self.lim_w[c, k] = (F_, Mx)
            ct_change = 0.0
            for c in range(self.n_cars):
                y = rows @ X1[c * nf:(c + 1) * nf]
                if m.contact_name == "linear":  # a spring of constant stiffness k_H0
                    P = P0 + m.ct_kH[b].ravel() * (rc[c] - y)
                    new = m.ct_kH[b].ravel() * rc[c]
                else:
                    delta = m.ct_d0[b].ravel() + rc[c] - y
                    P = np.where(delta > 0.0, np.maximum(delta, 0.0) / m.ct_G, 0.0) ** 1.5
                    new = P - P0 + m.ct_kH[b].ravel() * y
                if self.nc:
                    ct_change = max(ct_change, float(np.max(np.abs(new - self.ct_f[c]) / P0)))
                self.ct_f[c] = new
                self.ct_P[c] = P
            cr_change = self._creep(X1, G, r) if self.ncr else 0.0
            if ((nm == 0 or change <= m.lim_tol * m.lim_f0) and ct_change <= m.ct_tol
                    and cr_change <= m.ct_tol):
                break
        Xdd1 = a0 * (X1 - self.X) - a2 * self.Xd - self.Xdd
        self.Xd = a1 * (X1 - self.X) - self.Xd
        self.Xdd = Xdd1
        self.X = X1
        self.t = t1

    def _creep(self, X1, G, r) -> float:
        """New guidance forces beyond the linear creep damping for the iterate ``X1``
        (limenv.sim.stages.creep's definitions in full-vector form); their largest change
        relative to the static wheel load. The guidance law is the independent numpy twin
        ``creep_twin.naive_wheelset_guidance``, not the compiled one."""
        m, b, nf, v = self.m, 0, self.nf, self.m.speed[0]
        X1d = m.a1 * (X1 - self.X) - self.Xd
        qs = slice(self.n_cars * nf, self.N)
        q1, q1d = X1[qs], X1d[qs]
        worst = 0.0
        for c in range(self.n_cars):
            u1, u1d = X1[c * nf:(c + 1) * nf], X1d[c * nf:(c + 1) * nf]
            for w in range(self.ncr // 2):
                iy = m.ws_iface[w, 0]
                ry, rp = m.cr_rows[b][2 * w], m.cr_rows[b][2 * w + 1]
                y = ry @ u1 - (G[c, iy, 0] @ q1 + r[c, iy, 0])
                yd = ry @ u1d - (G[c, iy, 0] @ q1d + v * G[c, iy, 1] @ q1 + r[c, iy, 1])
                psi = rp @ u1 - G[c, iy, 1] @ q1 - r[c, iy, 1] / v
                P = self.ct_P[c, 2 * w:2 * w + 2]
                P0 = m.ct_P0[b][w]
                ratio = np.where(P > 0.0, P / P0, 0.0)
                scale = np.stack([ratio ** (2 / 3), ratio ** (2 / 3), ratio, ratio ** (4 / 3)], 1)
                coef = m.cr_coef[b][w] * scale
                # on a curve the wheelset's yaw rate relative to the rails: its rate in the
                # track frame plus the frame's, V kappa
                kappa = 0.0
                if self.curve is not None:
                    xw = m.x_front0[b] + v * self.t + v * m.dt + m.car_off[c] + m.iface_off[iy]
                    kappa = float(self.curve.alignment.curvature(xw))
                fy, mz, ql, qr = (float(f) for f in naive_wheelset_guidance(
                    y, psi, yd, rp @ u1d + v * kappa, v, m.cr_r0, m.cr_b, P[0], P[1], coef[0], coef[1],
                    m.cr_mu, m.cr_clear, m.cr_kf, m.cr_y0, m.cr_dy, m.cr_table))
                new = np.array([fy + m.cr_damp[b][w, 0] * yd, mz + m.cr_damp[b][w, 1] * (rp @ u1d)])
                old = self.cr_f[c, 2 * w:2 * w + 2]
                worst = max(worst, abs(new[0] - old[0]) / P0.mean(),
                            abs(new[1] - old[1]) / (m.cr_b * P0.mean()))
                self.cr_f[c, 2 * w:2 * w + 2] = new
                self.cr_Q[c, 2 * w:2 * w + 2] = (ql, qr)
        return worst

    @property
    def q(self):
        return self.X[self.n_cars * self.nf:]

    def u(self, c):
        return self.X[c * self.nf:(c + 1) * self.nf]


# ----------------------------------------------------------------------------------------
# Twins of the stages of the compiled step (limenv.sim.stages), one each, in plain numpy.
# Arrays as the stages take them; each returns what its stage writes.


def naive_newmark_history(q, qd, qdd, cdamp, a0, a1, a2):
    """(hv, ha, rhs0): q' = a1 q1 + hv, q'' = a0 q1 + ha, rhs0 = -(ha + c hv)."""
    hv = -a1 * q - qd
    ha = -a0 * q - a2 * qd - qdd
    return hv, ha, -(ha + cdamp * hv)


def naive_actuator_lag(act_cmd, lag_coef, f_act):
    return f_act + lag_coef * (act_cmd.reshape(f_act.shape) - f_act)


def naive_track_input(m, b, xf, hv, ha):
    """(onb, G, rslope, wc) of every car's interface coordinates at front position xf.

    G holds the shapes of the modes with amplitude in the coordinate's component
    (``comp_start`` onwards, the model's definition); the others are zero.
    """
    n_cars, ni, n = m.car_off.shape[0], m.iface_comp.shape[0], m.diag_a.shape[0]
    v = m.speed[b]
    onb = np.zeros((n_cars, ni), dtype=np.int64)
    G = np.zeros((n_cars, ni, 3, n))
    rslope = np.zeros((n_cars, ni))
    wc = np.zeros((n_cars, ni, 3))
    for c in range(n_cars):
        for k in range(ni):
            x = xf + m.car_off[c] + m.iface_off[k]
            comp = m.iface_comp[k]
            onb[c, k] = 0.0 <= x <= m.bridge_len
            G[c, k] = shapes_at(m.shape, m.elem_len, m.bridge_len, x)[comp]
            G[c, k, :, :m.comp_start[comp]] = 0.0
            if m.iface_irr[k] == 2:  # the plate: its table's plane (no rates)
                r = np.array([plate_at(m, b, x, 0 if comp == 2 else 2), 0.0, 0.0])
                rslope[c, k] = plate_at(m, b, x, 1) if comp == 2 else 0.0
            else:
                r = (irregularity_at(m.irr[b], m.irr_x0[b], m.irr_dx, x, comp, v)
                     if m.iface_irr[k] else np.zeros(3))
                rslope[c, k] = r[1] / v
            g0, g1 = G[c, k, 0], G[c, k, 1]
            wc[c, k] = r + np.array([0.0, g0 @ hv, g0 @ ha + 2 * v * g1 @ hv])
    return onb, G, rslope, wc


def naive_contact_input(m, b, n_cars, xf):
    """Rail irregularity under each wheel (n_cars, nc): z_left, z_right per wheelset."""
    v = m.speed[b]
    nc = m.ct_rows.shape[1]
    out = np.zeros((n_cars, nc))
    for c in range(n_cars):
        for w in range(nc // 2):
            x = xf + m.car_off[c] + m.iface_off[m.ws_iface[w, 2]]
            rz = irregularity_at(m.irr[b], m.irr_x0[b], m.irr_dx, x, 2, v)[0]
            rr = irregularity_at(m.irr[b], m.irr_x0[b], m.irr_dx, x, 1, v)[0]
            out[c, 2 * w] = rz + m.half_spacing * rr
            out[c, 2 * w + 1] = rz - m.half_spacing * rr
    return out


def naive_apply_contact_forces(m, b, ct_f, ubar, fc):
    """(ubar, fc) with the contact forces: Khat^-1 N E and -Q Khat^-1 N E."""
    N = m.ct_rows[b].T  # (nf, nc)
    Kinv = m.Khat_inv[b]
    return (ubar + (Kinv @ N @ ct_f.T).T, fc - (m.Q[b] @ Kinv @ N @ ct_f.T).T)


def naive_apply_creep_forces(m, b, cr_f, ubar, fc):
    """(ubar, fc) with the guidance forces: Khat^-1 N E and -Q Khat^-1 N E through the
    lateral and yaw rows, and the lateral force reversed on each wheelset's track
    coordinate."""
    N = m.cr_rows[b].T  # (nf, ncr)
    Kinv = m.Khat_inv[b]
    fc = fc - (m.Q[b] @ Kinv @ N @ cr_f.T).T
    for w in range(cr_f.shape[1] // 2):
        fc[:, m.ws_iface[w, 0]] -= cr_f[:, 2 * w]
    return ubar + (Kinv @ N @ cr_f.T).T, fc


def naive_creep_wheel_outputs(cr_Q, ct_P):
    """(each wheel's lateral force on its rail, the per-wheel Q/P of the worse wheel) from
    the rails' lateral forces on the wheels and the wheel loads (n_cars, 2 n_ws)."""
    n_cars, n = cr_Q.shape
    Q = -cr_Q.reshape(n_cars, n // 2, 2)
    P = ct_P.reshape(n_cars, n // 2, 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(P > 0.0, np.abs(Q) / P, np.inf)
    return Q, ratio.max(axis=2)


def naive_contact_forces(m, b, u1, ct_r, ct_f):
    """Hertz forces (n_cars, nc), the Newton update of ct_f and its largest relative change,
    from the dense compliance N^T Khat^-1 N restricted to each wheelset's two contacts."""
    N = m.ct_rows[b].T
    S = N.T @ m.Khat_inv[b] @ N
    P0 = m.ct_P0[b].ravel()
    kH = m.ct_kH[b].ravel()
    P_all, new_f = np.zeros_like(ct_f), np.zeros_like(ct_f)
    for c in range(ct_f.shape[0]):
        y = N.T @ u1[c]
        delta = m.ct_d0[b].ravel() + ct_r[c] - y
        P = np.where(delta > 0.0, (np.maximum(delta, 0.0) / m.ct_G) ** 1.5, 0.0)
        dP = np.where(delta > 0.0, 1.5 * P / np.where(delta > 0.0, delta, 1.0), 0.0)
        g = ct_f[c] - (P - P0 + kH * y)
        for w in range(ct_f.shape[1] // 2):
            i = slice(2 * w, 2 * w + 2)
            J = np.eye(2) - (kH[i] - dP[i])[:, None] * S[i, i]
            new_f[c, i] = ct_f[c, i] - np.linalg.solve(J, g[i])
        P_all[c] = P
    return P_all, new_f, float(np.max(np.abs(new_f - ct_f) / P0))


def naive_car_rhs(m, b, u, ud, udd, f_act, wc):
    """(base_u, ubar0, fc0) per car with the dense condensed matrices."""
    hu_v = -m.a1 * u - ud
    hu_a = -m.a0 * u - m.a2 * ud - udd
    base = np.stack([-m.M[b] @ hu_a[c] - m.C[b] @ hu_v[c] - m.K_uw[b] @ wc[c, :, 0]
                     - m.C_uw[b] @ wc[c, :, 1] + m.B_act[b] @ f_act[c]
                     for c in range(u.shape[0])])
    ubar0 = base @ m.Khat_inv[b].T
    fc0 = np.stack([m.f_static[b] - m.C_wu[b] @ hu_v[c] - m.Q[b] @ ubar0[c]
                    - m.K_ww[b] @ wc[c, :, 0] - m.C_ww[b] @ wc[c, :, 1] - m.M_ww[b] @ wc[c, :, 2]
                    for c in range(u.shape[0])])
    return base, ubar0, fc0


def naive_modal_matrix(m, b, G, onb):
    """The coupled modal matrix (before factorisation): diag(a) + sum G^T (T0 G + T1 G' +
    T2 G'') over the coordinates on the bridge."""
    A = np.diag(m.diag_a)
    for c in range(G.shape[0]):
        g = G[c] * onb[c][:, None, None]
        A = A + g[:, 0].T @ (m.T0[b] @ g[:, 0] + m.T1[b] @ g[:, 1] + m.T2[b] @ g[:, 2])
    return A


def naive_apply_lim_forces(m, b, ubar0, fc0, lim_u, lim_w):
    """(ubar, fc) with the LIM forces lim_u on the bogies and lim_w on the plates."""
    ubar = ubar0 + np.einsum("kji,ckj->ci", m.KB[b], lim_u)
    fc = fc0 - np.einsum("kji,ckj->ci", m.QKB[b], lim_u)
    for k, (pz, pr) in enumerate(m.motor_iface):
        fc[:, pz] += lim_w[:, k, 0] - m.lim_f0
        fc[:, pr] += lim_w[:, k, 1]
    return ubar, fc


def naive_modal_load(rhs0, fc, G, onb):
    return rhs0 + sum(G[c, :, 0].T @ (fc[c] * onb[c]) for c in range(G.shape[0]))


def naive_car_response(m, b, q1, ubar, wc, G, onb):
    """(u1, gq, w1) for the modal solution q1."""
    v = m.speed[b]
    gq = np.einsum("ckdj,j->ckd", G, q1) * onb[:, :, None]
    wq = gq[:, :, 0]
    wqd = m.a1 * gq[:, :, 0] + v * gq[:, :, 1]
    u1 = ubar - wq @ m.P_K[b] - wqd @ m.P_C[b]
    return u1, gq, gq[:, :, 0] + wc[:, :, 0]


def naive_lim_force(params, dz, slope_x, slope_y, current_factor):
    """(F, M_y, M_x) of the paper's quadratic density over the footprint by 3 x 3 tensor
    Gauss-Legendre points (exact for the cubic integrands), for footprints inside the
    valid gap range."""
    z0, length, width, c0, c1, c2, g_lo, g_hi = params[1:9]
    assert params[0] == 0.0, "paper law only"
    nodes, weights = np.polynomial.legendre.leggauss(3)
    xi = 0.5 * length * nodes
    eta = 0.5 * width * nodes
    w = np.outer(weights, weights) * (0.25 * length * width)
    X, Y = np.meshgrid(xi, eta, indexing="ij")
    Z = z0 + dz + slope_x * X + slope_y * Y
    assert g_lo <= Z.min() and Z.max() <= g_hi
    f = (c2 * Z**2 + c1 * Z + c0) * w * current_factor
    return f.sum(), (X * f).sum(), (Y * f).sum()


def naive_lim_forces(m, b, u1, w1, gq, rslope, currents, lim_u):
    """(lim_u, lim_w, gap, gap_min, change, collide) of every motor (paper Eqs. 2-3, 9)."""
    n_cars, nm = lim_u.shape[:2]
    new_u = np.zeros_like(lim_u)
    new_w = np.zeros((n_cars, nm, 2))
    gap = np.zeros((n_cars, nm))
    gap_min = np.zeros((n_cars, nm))
    for c in range(n_cars):
        for k in range(nm):
            iz, ir, ip = m.motor_dofs[k]
            pz, pr = m.motor_iface[k]
            dz = u1[c, iz] - w1[c, pz]
            sx = -u1[c, ip] - (gq[c, pz, 1] + rslope[c, pz])
            sy = u1[c, ir] - w1[c, pr]
            F, My, Mx = naive_lim_force(m.lim_params, dz, sx, sy, currents[c * nm + k] ** 2)
            new_u[c, k] = (m.lim_f0 - F, -Mx, My)
            new_w[c, k] = (F, Mx)
            gap[c, k] = m.lim_z0 + dz
            gap_min[c, k] = gap[c, k] - abs(sx) * m.lim_half_len - abs(sy) * m.lim_half_wid
    d = np.abs(new_u - lim_u) / np.array([1.0, m.lim_half_wid, m.lim_half_len])
    return new_u, new_w, gap, gap_min, d.max(), bool((gap_min <= m.min_clearance).any())


def naive_newmark_update(q1, u1, a0, a1, a2, q, qd, qdd, u, ud, udd):
    """New (q, qd, qdd, u, ud, udd) and whether all are finite."""
    out = []
    for x1, x, xd, xdd in ((q1, q, qd, qdd), (u1, u, ud, udd)):
        out += [x1.copy(), a1 * (x1 - x) - xd, a0 * (x1 - x) - a2 * xd - xdd]
    return (*out, bool(np.isfinite(q1).all() and np.isfinite(u1).all()))


def naive_deck_outputs(m, b, q, qdd, G, onb):
    """(displacement, acceleration, quasi-static displacement) at the midspans, (n_spans, 2)."""
    qs = naive_modal_load(np.zeros_like(q), np.broadcast_to(m.f_static[b], onb.shape), G, onb)
    return m.midspan @ q, m.midspan @ qdd, m.midspan @ (qs / m.omega2)


def naive_car_outputs(m, b, u, udd, f_act):
    """(car-body accelerations, strokes, actuator forces) per car."""
    return udd @ m.obs_rows.T, u @ m.B_act[b], f_act.copy()


def naive_interface_forces(m, b, q1, fc, G, onb):
    """(gq with G'' q, fk): f = fc - (T0 G q + T1 G' q + T2 G'' q) per car."""
    gq = np.einsum("ckdj,j->ckd", G, q1) * onb[:, :, None]
    fk = fc - (gq[:, :, 0] @ m.T0[b].T + gq[:, :, 1] @ m.T1[b].T + gq[:, :, 2] @ m.T2[b].T)
    return gq, fk


def naive_wheel_outputs(m, b, fk):
    """(P (n_cars, nws, 2) left/right, H, Q/P flange-side, Q/P proportional, dP/P, each
    wheel's lateral force Q (n_cars, nws, 2: all of H on the flange-side wheel), Q/P per
    wheel (the worse wheel))."""
    def pick(col):
        return np.where(col >= 0, fk[:, np.maximum(col, 0)], 0.0)

    H, fr, fz = pick(m.ws_iface[:, 0]), pick(m.ws_iface[:, 1]), fk[:, m.ws_iface[:, 2]]
    P = -fz
    PL, PR = 0.5 * (P - fr / m.half_spacing), 0.5 * (P + fr / m.half_spacing)
    loads = np.stack([PL, PR], axis=-1)
    flange = np.where(H >= 0.0, PL, PR)
    with np.errstate(divide="ignore"):
        qp_flange = np.where(flange > 0.0, np.abs(H) / flange, np.inf)
        qp_prop = np.where(P > 0.0, np.abs(H) / P, np.inf)
    dpp = (m.P_static[b] - loads) / m.P_static[b]
    Q = np.stack([np.where(H >= 0.0, H, 0.0), np.where(H < 0.0, H, 0.0)], axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        per_wheel = np.where(loads > 0.0, np.abs(Q) / loads, np.inf)
    return loads, H, qp_flange, qp_prop, dpp, Q, per_wheel.max(axis=-1)


def naive_step(m, b, st, currents, act_cmd):
    """One physics step of simulation ``b`` from the state ``st`` as the pipeline of the
    stage twins above, with a dense solve of the modal system; returns the new state and
    the outputs by name (the stages' order of ``limenv.sim.kernel``)."""
    a0, a1, a2 = m.a0, m.a1, m.a2
    q, qd, qdd, u, ud, udd = (x[b] for x in (st.q, st.qd, st.qdd, st.u, st.ud, st.udd))
    t1 = st.t[b] + m.dt
    xf = m.x_front0[b] + m.speed[b] * t1
    hv, ha, rhs0 = naive_newmark_history(q, qd, qdd, m.cdamp, a0, a1, a2)
    f_act = naive_actuator_lag(act_cmd, m.lag_coef, st.f_act[b])
    onb, G, rslope, wc = naive_track_input(m, b, xf, hv, ha)
    _, ubar0, fc0 = naive_car_rhs(m, b, u, ud, udd, f_act, wc)
    A = naive_modal_matrix(m, b, G, onb)
    lim_u, lim_w = st.lim_u[b].copy(), st.lim_w[b].copy()
    iters = 0
    while iters < m.lim_maxit:
        iters += 1
        ubar, fc = naive_apply_lim_forces(m, b, ubar0, fc0, lim_u, lim_w)
        q1 = np.linalg.solve(A, naive_modal_load(rhs0, fc, G, onb))
        u1, gq, w1 = naive_car_response(m, b, q1, ubar, wc, G, onb)
        lim_u, lim_w, gap, gap_min, change, collide = naive_lim_forces(m, b, u1, w1, gq, rslope,
                                                                       currents, lim_u)
        if change <= m.lim_tol * m.lim_f0:
            break
    q, qd, qdd, u, ud, udd, finite = naive_newmark_update(q1, u1, a0, a1, a2, q, qd, qdd, u, ud,
                                                          udd)
    if m.plate_xi.size:
        gap_min, collide = naive_plate_clearance(m, b, xf, u1, w1, gq, rslope)
    out = dict(t=t1, x_front=xf, gap=gap, gap_min=gap_min, lim_force=lim_w[:, :, 0],
               lim_iters=iters)
    out.update(zip(("deck_disp", "deck_acc", "deck_static"),
                   naive_deck_outputs(m, b, q, qdd, G, onb), strict=True))
    out.update(zip(("obs_acc", "stroke", "act_force"), naive_car_outputs(m, b, u, udd, f_act),
                   strict=True))
    _, fk = naive_interface_forces(m, b, q1, fc, G, onb)
    out.update(zip(("wheel_load", "lateral_force", "qp_flange", "qp_prop", "dpp",
                    "wheel_lateral_force", "qp_wheel"), naive_wheel_outputs(m, b, fk), strict=True))
    if m.tilt_gravity:
        naive_track_plane(m, b, xf, w1, out)
    state = dict(q=q, qd=qd, qdd=qdd, u=u, ud=ud, udd=udd, f_act=f_act, lim_u=lim_u, lim_w=lim_w)
    return state, out
