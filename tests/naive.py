"""Slow, obviously correct reference twin of the coupled step.

Every step assembles the full coupled mass, damping and stiffness matrices of all cars'
free DOF and the bridge modal coordinates (paper Eq. 13 after substituting Eq. 12) and
solves them densely with Newmark average acceleration. The LIM force is iterated in the
same fixed-point way as the compiled kernel, so both solve the same discrete problem.
"""

from __future__ import annotations

import numpy as np

from limenv.lim import lim_force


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


class DenseTwin:
    """Reference integrator for simulation 0 of a ``BatchSimulator`` (same inputs)."""

    def __init__(self, batch):
        m = batch.model
        self.m = m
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
                if m.iface_irr[k]:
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
        a0, a1, a2 = m.a0, m.a1, m.a2
        Keff = Kf + a0 * Mf + a1 * Cf
        hist = Mf @ (a0 * self.X + a2 * self.Xd + self.Xdd) + Cf @ (a1 * self.X + self.Xd)
        nm = m.motor_dofs.shape[0]
        for _ in range(m.lim_maxit):
            F = F0 + hist
            for c in range(self.n_cars):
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
                    F_, My, Mx = lim_force(u[iz] - w[pz], -u[ip] - plate_slope, u[ir] - w[pr],
                                           cf * cf, m.lim_params)[:3]
                    new_u = np.array([-(F_ - m.lim_f0), -Mx, My])
                    d = max(abs(new_u[0] - self.lim_u[c, k, 0]),
                            abs(new_u[1] - self.lim_u[c, k, 1]) / m.lim_half_wid,
                            abs(new_u[2] - self.lim_u[c, k, 2]) / m.lim_half_len)
                    change = max(change, d)
                    self.lim_u[c, k] = new_u
                    self.lim_w[c, k] = (F_, Mx)
            if nm == 0 or change <= m.lim_tol * m.lim_f0:
                break
        Xdd1 = a0 * (X1 - self.X) - a2 * self.Xd - self.Xdd
        self.Xd = a1 * (X1 - self.X) - self.Xd
        self.Xdd = Xdd1
        self.X = X1
        self.t = t1

    @property
    def q(self):
        return self.X[self.n_cars * self.nf:]

    def u(self, c):
        return self.X[c * self.nf:(c + 1) * self.nf]
