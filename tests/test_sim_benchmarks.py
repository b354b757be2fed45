"""The coupled solver against published moving-load solutions."""

import numpy as np
import pytest

from limenv.bridge.model import uniform_beam_bridge
from limenv.lim import LimConfig
from limenv.sim import kernel
from limenv.sim.assembly import build_kernel_model, initial_state, workspace_for
from limenv.sim.contacts import CONTACTS
from limenv.sim.outputs import OutputSchema
from limenv.sim.results import VERTICAL
from limenv.vehicle import sprung_mass_car


def run_single_vehicle(bridge, car, speed, dt, n_steps, x0=0.0):
    """One vehicle from x0 over a bridge with a perfect track; per-step outputs."""
    irr = np.zeros((4, 3, 3))
    rigid = CONTACTS["rigid"]
    shared, passages, _, (cs, cp) = build_kernel_model(bridge, [car], [speed], [x0], [irr], [x0 - 1.0],
                                             1e3, np.zeros(1), LimConfig(), dt, 0.0,
                                             contact=rigid)
    st = initial_state(shared, passages, 1)
    ws = workspace_for(shared, passages, 1)
    schema = OutputSchema.of_model(shared, passages, 1)
    out = np.zeros((1, n_steps, schema.width))
    done = np.zeros(1, dtype=np.int64)
    kernel.step_batch(shared, passages, st, ws, schema.layout, cs, cp, rigid.state(1, 1, cp),
                      rigid.scratch(1, 1, cp), np.ones((1, 0)), np.zeros((1, 0)), np.array([n_steps]), out,
                      done)
    assert done[0] == n_steps
    return out[0], schema


def test_moving_sprung_mass_biggs_yang_yau():
    """docs/MODEL.md: L = 25 m, EI = 2.87 GPa x 2.90 m^4, m = 2303 kg/m, 5750 kg on 1595 kN/m,
    undamped, 100 km/h, 10 modes: max midspan deflection 2.408 mm (static 2.206 mm)."""
    L, EI, m = 25.0, 2.87e9 * 2.90, 2303.0
    bridge = uniform_beam_bridge(L, EI, m, n_elem=20, n_modes=10)
    car = sprung_mass_car(5750.0, 1595e3, 0.0)
    v = 100 / 3.6
    out, schema = run_single_vehicle(bridge, car, v, 1e-3, int(np.ceil(L / v / 1e-3)))
    w_max = -schema.view(out, "deck_disp")[:, 0, VERTICAL].min()
    assert w_max == pytest.approx(2.408e-3, rel=0.01)


@pytest.mark.parametrize("dt", [1e-3, 2.5e-4])
def test_sprung_mass_wheel_force_balance(dt):
    """A very soft, heavy-damped sprung mass crawling over the span: the wheel force the
    kernel reports stays the weight and the midspan deflection follows the influence line
    P a (3 L^2 - 4 a^2) / (48 EI) for a load at a <= L/2."""
    L, EI, m = 20.0, 5e9, 5000.0
    bridge = uniform_beam_bridge(L, EI, m, n_elem=16, n_modes=12, damping_ratio=0.05)
    mass = 2000.0
    car = sprung_mass_car(mass, 2e5, 2e5)
    v = 0.5  # m/s: quasi-static
    n = int(0.5 * L / v / dt)
    out, schema = run_single_vehicle(bridge, car, v, dt, n)
    a = schema.view(out, "x_front")
    P = mass * 9.81
    w_ref = P * a * (3 * L**2 - 4 * a**2) / (48 * EI)
    w = -schema.view(out, "deck_disp")[:, 0, VERTICAL]
    late = a > 0.25 * L
    np.testing.assert_allclose(w[late], w_ref[late], rtol=2e-3)
    load = schema.view(out, "wheel_load")[:, 0, 0].sum(axis=-1)
    np.testing.assert_allclose(load[late], P, rtol=2e-3)
