"""The creep contact's guidance update on curves and on the flange (limenv.sim.stages.creep):
the law's tangent at the iterate against central differences of the naive twin's law, and
the passage on the flange converging in few passes to what a much tighter tolerance gives."""

from dataclasses import replace

import numpy as np
import pytest
from creep_twin import naive_wheelset_guidance

from limenv.sim import Scenario, Simulator
from limenv.sim.stages.creep import iterate_tangent, iterate_update
from limenv.track.alignment import Alignment


@pytest.fixture(scope="module")
def creep_sim():
    return Simulator(Scenario(contact="creep", n_cars=1, speed_kmh=50.0))


def _naive_E(cs, cp, w, state, P, coef, a1, V):
    """E = F + c (y', psi') of the naive law at ``state`` = (y, psi, y', psi')."""
    y, psi, yd, pd = state
    fy, mz = naive_wheelset_guidance(y, psi, yd, pd, V, cs.r0, cs.b, P[0], P[1], coef[0],
                                     coef[1], cs.mu, cs.clear, cs.kf, cs.y0, cs.dy,
                                     cs.table)[:2]
    return np.array([float(fy) + cp.damp[0, w, 0] * yd, float(mz) + cp.damp[0, w, 1] * pd])


@pytest.mark.parametrize("y", [-9.6e-3, 9.4e-3, -4e-3])
def test_iterate_tangent_is_the_derivative_of_the_law(creep_sim, y):
    """``iterate_tangent`` on and off the flange (|y| beyond and within the 9 mm flangeway,
    a 6 mrad angle of attack that saturates the creep forces, loads off their static values)
    equals central differences of the naive twin's law (tests/creep_twin.py) along
    ``(y, y') += (h, a1 h)`` and ``(psi, psi') += (h, a1 h)``, and ``iterate_update`` is
    ``(I - D S)^-1``; on the flange ``D`` holds the flange stiffness."""
    b = creep_sim.batch
    cs, cp = b.contact_shared, b.contact_passages
    a1, V, w = b.shared.a1, float(b.passages.speed[0]), 0
    P = cp.P0[0, w] * np.array([1.08, 0.93])
    coef = np.stack([cp.coef[0, w, s] * np.array([(P[s] / cp.P0[0, w, s]) ** e for e in
                                                  (2 / 3, 2 / 3, 1.0, 4 / 3)])
                     for s in range(2)])
    state = np.array([y, -6e-3 * np.sign(y), 2e-3, -1e-3])
    E0 = _naive_E(cs, cp, w, state, P, coef, a1, V) - cp.damp[0, w] * state[2:]
    fy, mz = E0
    D = np.array(iterate_tangent(*state, V, a1, fy, mz, cs, P[0], P[1], coef[0], coef[1],
                                 0.0, cp.damp[0, w])).reshape(2, 2)
    h = 1e-8
    ref = np.zeros((2, 2))
    for k in range(2):
        dx = np.zeros(4)
        dx[k], dx[k + 2] = h, a1 * h
        ref[:, k] = (_naive_E(cs, cp, w, state + dx, P, coef, a1, V)
                     - _naive_E(cs, cp, w, state - dx, P, coef, a1, V)) / (2 * h)
    scale = np.abs(ref).max()
    assert np.abs(D - ref).max() <= 1e-3 * scale  # forward differences of 1e-7 m, rad
    cs0 = cs._replace(kf=0.0)
    E_nf = _naive_E(cs0, cp, w, state, P, coef, a1, V) - cp.damp[0, w] * state[2:]
    no_flange = np.array(iterate_tangent(*state, V, a1, *E_nf, cs0, P[0], P[1], coef[0],
                                         coef[1], 0.0, cp.damp[0, w])).reshape(2, 2)
    flange = -cs.kf if abs(y) > cs.clear else 0.0
    assert D[0, 0] - no_flange[0, 0] == pytest.approx(flange, rel=1e-6, abs=1e-6 * cs.kf)
    S = cp.g_S[0, w]
    J = np.array(iterate_update(*state, V, a1, fy, mz, cs, P[0], P[1], coef[0], coef[1], 0.0,
                                cp.damp[0, w], S)).reshape(2, 2)
    np.testing.assert_allclose(J, np.linalg.inv(np.eye(2) - D @ S), rtol=1e-12)


def _flange_run(tol: float):
    """One car on a rough track into R = 150 m (the leading wheelsets on the flange) at
    50 km/h, 40 mm cant; the contact tolerance ``tol``."""
    al = Alignment(np.array([-400.0, -120.0, -80.0, 700.0]),
                   np.array([0.0, 0.0, 1 / 150.0, 1 / 150.0]), np.array([0.0, 0.0, 0.04, 0.04]))
    sc = Scenario(speed_kmh=50.0, n_cars=1, contact="creep", alignment=al, run_in=120.0)
    sim = Simulator(replace(sc, hertz=replace(sc.hertz, tol=tol)))
    sim.reset(1)
    v = sim.step(6000)
    assert int(sim.batch.state.status[0]) == 0
    return v.rows, sim.batch.layout


def test_flange_passage_converges_in_few_passes():
    """On the flange the update with the law's tangent at the iterate takes at most 6.5
    passes a step on average (with the centred tangent 10-11: the saturated creep forces
    lose the creep damping the centred tangent counts on), and the outputs equal a run at a
    100 times tighter tolerance to within that tolerance's scale: Q/P within 1e-6, wheel
    forces within 1e-6 of the static load."""
    rows, lay = _flange_run(1e-7)
    tight, _ = _flange_run(1e-9)
    y = rows[:, lay.wheelset_y:lay.wheelset_y + 4]
    on_flange = np.abs(y[:, 0]) > 9e-3
    assert on_flange[-2000:].all()
    passes = rows[on_flange, lay.lim_iters]
    assert passes.mean() <= 6.5
    qp = slice(lay.qp_wheel, lay.qp_wheel + 4)
    assert np.abs(rows[:, qp] - tight[:, qp]).max() <= 1e-6
    q = slice(lay.wheel_lateral_force, lay.wheel_lateral_force + 8)
    assert np.abs(rows[:, q] - tight[:, q]).max() <= 1e-6 * 6e4
