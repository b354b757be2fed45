"""Isolated simply supported Euler-Bernoulli span: closed forms and the Fryba table."""

from __future__ import annotations

import numpy as np
import pytest

from limenv.bridge import uniform_beam_bridge

# Biggs / Yang-Yau beam (docs/MODEL.md verification oracles)
L, EI, MASS = 25.0, 2.87e9 * 2.90, 2303.0


def closed_form_hz(j: int) -> float:
    """f_j = (j^2 pi / (2 L^2)) sqrt(EI / m)."""
    return j * j * np.pi / (2 * L * L) * np.sqrt(EI / MASS)


def test_first_four_frequencies_match_closed_form():
    beam = uniform_beam_bridge(L, EI, MASS, n_elem=20, n_modes=4)
    expected = np.array([closed_form_hz(j) for j in range(1, 5)])
    np.testing.assert_allclose(beam.frequencies_hz, expected, rtol=2e-3)


def test_first_frequency_converges_at_order_four():
    # consistent-mass Hermite elements: eigenvalue error O(h^4)
    meshes = np.array([4, 8, 16, 32])
    errors = [uniform_beam_bridge(L, EI, MASS, n_elem=int(n), n_modes=1).frequencies_hz[0]
              / closed_form_hz(1) - 1.0 for n in meshes]
    assert all(e > 0 for e in errors)  # consistent mass bounds the frequency from above
    order = np.polyfit(np.log(1.0 / meshes), np.log(errors), 1)[0]
    assert 3.8 < order < 4.2, order


def test_static_midspan_deflection_fe_and_modal_sum():
    beam = uniform_beam_bridge(L, EI, MASS, n_elem=20, n_modes=20)
    P = 1.0e5
    exact = P * L**3 / (48 * EI)
    N = beam.track_interpolation(L / 2)  # (3, n_free)
    u = np.linalg.solve(beam.stiffness_matrix, N.T @ np.array([0.0, 0.0, -P]))
    assert (N @ u)[2] == pytest.approx(-exact, rel=1e-3)
    phi_mid = beam.track_table.evaluate(L / 2)[2]
    modal = -P * np.sum(phi_mid**2 / beam.omega**2)
    assert modal == pytest.approx(-exact, rel=1e-3)


def _table_values(table, x: np.ndarray, component: int) -> np.ndarray:
    """Vectorized track-table evaluation, (len(x), n_modes)."""
    k = np.clip((x // table.element_length).astype(int), 0, table.coef.shape[0] - 1)
    s = x - k * table.element_length
    c = table.coef[k, component]  # (nx, n_modes, 4)
    return c[..., 0] + s[:, None] * (c[..., 1] + s[:, None] * (c[..., 2] + s[:, None] * c[..., 3]))


def moving_force_daf(alpha: float, zeta: float, steps_per_period: int = 2000) -> float:
    """Max midspan deflection / (P L^3 / 48 EI) while a constant force crosses the span.

    Modal equations q'' + 2 zeta w q' + w^2 q = -P phi(vt), Newmark average
    acceleration from rest.
    """
    beam = uniform_beam_bridge(L, EI, MASS, n_elem=20, n_modes=10, damping_ratio=zeta)
    P = 1.0
    f1 = closed_form_hz(1)
    v = alpha * 2 * f1 * L  # alpha = v / (2 f1 L)
    dt = 1.0 / (f1 * steps_per_period)
    n = int(np.ceil(L / v / dt))
    t = np.arange(n + 1) * dt
    t[-1] = L / v
    force = -P * _table_values(beam.track_table, v * t, 2)
    phi_mid = beam.track_table.evaluate(L / 2)[2]
    w, c = beam.omega, beam.modal_damping
    q, qd = np.zeros_like(w), np.zeros_like(w)
    qdd = force[0] - c * qd - w**2 * q
    w_max = 0.0
    for i in range(1, n + 1):
        h = t[i] - t[i - 1]
        k_eff = w**2 + 2 * c / h + 4 / h**2
        q_new = (force[i] + 4 / h**2 * q + 4 / h * qd + qdd + c * (2 / h * q + qd)) / k_eff
        qd_new = 2 / h * (q_new - q) - qd
        qdd = 4 / h**2 * (q_new - q) - 4 / h * qd - qdd
        q, qd = q_new, qd_new
        w_max = max(w_max, -float(phi_mid @ q))
    return w_max / (P * L**3 / (48 * EI))


@pytest.mark.parametrize(("alpha", "zeta", "expected"), [
    (0.1, 0.0, 1.0965), (0.5, 0.0, 1.705), (0.617, 0.0, 1.7317), (1.0, 0.0, 1.548),
    (0.605, 0.02, 1.682)])
def test_fryba_moving_force_amplification(alpha, zeta, expected):
    assert moving_force_daf(alpha, zeta) == pytest.approx(expected, rel=5e-3)


def test_uniform_beam_rejects_bad_arguments():
    with pytest.raises(ValueError, match="EI"):
        uniform_beam_bridge(L, -1.0, MASS)
    with pytest.raises(ValueError, match="n_modes"):
        uniform_beam_bridge(L, EI, MASS, n_elem=2, n_modes=5)
