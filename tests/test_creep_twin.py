"""The numpy twin of the guidance law (tests/creep_twin.py) against the compiled
``limenv.vehicle.guidance.wheelset_guidance``, which the coupled step uses."""

import numpy as np
import pytest
from creep_twin import naive_wheelset_guidance, naive_wheelset_guidance_parts

from limenv.sim import BatchSimulator, Scenario
from limenv.vehicle.guidance import CreepContact, wheelset_guidance
from limenv.vehicle.wheel_profile import WheelProfile


@pytest.fixture(scope="module")
def creep_data():
    """The shared creep data and the static Kalker coefficients and loads of the default
    creep car, as the step gets them."""
    batch = BatchSimulator([Scenario(contact="creep")])
    return batch.contact_shared, batch.contact_passages.coef[0], batch.contact_passages.P0[0]


def _states(rng, n, coef0, P0):
    """Random wheelset states: y within +-12 mm (flange engaged beyond 9 mm) and some beyond
    the table, yaw, rates, unequal loads (coefficients scaled to them), 10-100 m/s."""
    y = np.concatenate([rng.uniform(-12e-3, 12e-3, n - 8),
                        [-20e-3, -15e-3, -9e-3, 0.0, 9e-3, 15e-3, 20e-3, 1e-9]])
    psi = rng.uniform(-4e-3, 4e-3, n) * rng.choice([0.0, 0.1, 1.0], n)
    y_rate = rng.uniform(-0.3, 0.3, n) * rng.choice([0.0, 0.01, 1.0], n)
    psi_rate = rng.uniform(-0.3, 0.3, n) * rng.choice([0.0, 0.01, 1.0], n)
    speed = rng.uniform(10.0, 100.0, n)
    w = rng.integers(0, coef0.shape[0], n)
    loads = P0[w] * rng.uniform(0.3, 1.7, (n, 2))
    s = loads / P0[w]
    coef = coef0[w] * np.stack([s ** (2 / 3), s ** (2 / 3), s, s ** (4 / 3)], axis=-1)
    return y, psi, y_rate, psi_rate, speed, loads, coef


def _compare(rng, n, coef0, P0, shared_args):
    y, psi, y_rate, psi_rate, speed, loads, coef = _states(rng, n, coef0, P0)
    r0, b, mu, clear, kf, y0, dy, table = shared_args
    args = (r0, b)
    tail = (mu, clear, kf, y0, dy, table)
    want = np.array([wheelset_guidance(y[k], psi[k], y_rate[k], psi_rate[k], speed[k], *args,
                                       loads[k, 0], loads[k, 1], coef[k, 0], coef[k, 1], *tail)
                     for k in range(n)]).T
    *got, beta_l, beta_r = naive_wheelset_guidance_parts(
        y, psi, y_rate, psi_rate, speed, *args, loads[:, 0], loads[:, 1], coef[:, 0],
        coef[:, 1], *tail)
    got = np.array(got)
    scale = loads.mean()  # tiny absolute floor: 1e-13 of a wheel load [N], [N m]
    for name, g, w in zip(("F_y", "M_z", "Q_L", "Q_R"), got, want, strict=True):
        np.testing.assert_allclose(g, w, rtol=1e-10, atol=1e-13 * scale, err_msg=name)
    # the grid spans the linear, the partly and the fully saturated creep law, and the flange
    beta = np.concatenate([beta_l, beta_r])
    assert (beta < 0.3).sum() > 20 and ((beta > 1.0) & (beta < 3.0)).sum() > 20
    assert (beta > 3.0).sum() > 20
    assert (np.abs(y) > clear).sum() > 20
    # scalar call, as the dense twin makes it
    one = naive_wheelset_guidance(y[0], psi[0], y_rate[0], psi_rate[0], speed[0], *args,
                                  loads[0, 0], loads[0, 1], coef[0, 0], coef[0, 1], *tail)
    np.testing.assert_allclose(np.array(one, dtype=float), want[:, 0], rtol=1e-10,
                               atol=1e-13 * scale)


def test_naive_guidance_equals_compiled_on_default_creep_data(creep_data):
    """The twin and the compiled law agree to 1e-10 relative over random states on the
    default creep car's contact table (conical 1:20 on the CHN60 crown) and coefficients."""
    cs, coef0, P0 = creep_data
    _compare(np.random.default_rng(25), 600, coef0, P0,
             (cs.r0, cs.b, cs.mu, cs.clear, cs.kf, cs.y0, cs.dy, cs.table))


def test_naive_guidance_equals_compiled_on_worn_profile(creep_data):
    """Same on the worn (single-arc) tread, whose contact angles and rolling-radius
    difference vary strongly with y, and a lower friction coefficient."""
    cs, coef0, P0 = creep_data
    geo = CreepContact(profile=WheelProfile(kind="worn_arc")).geometry(cs.r0)
    assert np.ptp(geo.table[:, 1]) > 0.05  # contact angle varies across the table
    _compare(np.random.default_rng(26), 600, coef0, P0,
             (geo.wheel_radius, geo.half_spacing, 0.15, cs.clear, cs.kf, geo.y0, geo.dy,
              np.ascontiguousarray(geo.table)))


def test_naive_guidance_without_normal_load(creep_data):
    """A wheel without normal load carries no creep force and no normal-force share; the
    other wheel's forces are unchanged."""
    cs, coef0, _ = creep_data
    tail = (cs.mu, cs.clear, cs.kf, cs.y0, cs.dy, cs.table)
    zero = np.zeros(4)
    got = naive_wheelset_guidance(2e-3, 1e-3, 0.05, 0.02, 30.0, cs.r0, cs.b, 0.0, 6e4, zero,
                                  coef0[0, 1], *tail)
    want = wheelset_guidance(2e-3, 1e-3, 0.05, 0.02, 30.0, cs.r0, cs.b, 0.0, 6e4, zero,
                             coef0[0, 1], *tail)
    assert float(got[2]) == 0.0
    np.testing.assert_allclose(np.array(got, dtype=float), want, rtol=1e-12, atol=1e-9)
