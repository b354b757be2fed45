"""The curve-aware skyhook: the curve's quasi-static lateral acceleration at the sensors.

Oracles: the uncompensated acceleration V^2 / R - g h / (2 b0) of the circular curve (from
the preset's radius and cant), the stations of the body sensors from the solver's own car
offsets, the DC gain dt / (1 - alpha) of the leaky integrator (the plain skyhook's velocity
estimate in the steady curve), and the plain skyhook's actions on straight track (the
curve-aware one must not differ there, bit for bit).
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import limenv  # noqa: F401
from agents.controllers import Skyhook
from agents.curving import QuasiStaticLateral, body_sensor_offsets
from limenv.env.observation import POSITION_LABEL
from limenv.sim.presets import CURVED_RADIUS, PAPER_CASE_CURVED

ID = "LimBridge-v0"


def _passage(env, ctrl, seed=3):
    """Observations, infos and actions of one passage under ``ctrl``."""
    obs, info = env.reset(seed=seed)
    state, start, rows = None, True, []
    done = False
    while not done:
        action, state = ctrl.predict(obs, state, np.array([start]))
        start = False
        rows.append((obs, info, action, None if state is None else np.array(state)))
        obs, _, term, trunc, info = env.step(action)
        done = term or trunc
    return rows


def test_quasi_static_acceleration_is_the_uncompensated_acceleration_of_the_curve():
    env = gym.make(ID, task="curve", speed_kmh=70.0)
    cfg, labels = env.unwrapped.config, env.unwrapped.observation_labels
    veh = cfg.scenario.vehicle
    offsets = body_sensor_offsets(veh, cfg.scenario.n_cars).reshape(-1)
    q = QuasiStaticLateral.for_env(cfg, labels, offsets)
    # the station decoded from the observation is the env's front axle position when the
    # observation was taken (the task's sensor delay: one control step earlier)
    obs, info = env.reset(seed=0)
    assert cfg.sensor_delay == 1
    for _ in range(50):
        before = info["x_front"]
        obs, *_, info = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    front = q.stations(obs[None].astype(float))[0] - offsets
    assert front == pytest.approx(before, abs=1e-4)
    # in the circular curve: V^2 / R - g h / (2 b0), from the preset's radius and cant
    a = PAPER_CASE_CURVED.track_alignment
    mid = 0.5 * (a.x[np.argmax(a.kappa)] + a.x[::-1][np.argmax(a.kappa[::-1])])
    o = np.zeros((1, len(labels)))
    o[0, labels.index("speed")] = (70.0 / 3.6) / (100.0 / 3.6)
    o[0, labels.index(POSITION_LABEL)] = (mid - offsets[0]) / (
        cfg.scenario.bridge.n_spans * cfg.scenario.bridge.span_length)
    v = 70.0 / 3.6
    expected = v**2 / CURVED_RADIUS - veh.gravity * 1e-3 * PAPER_CASE_CURVED.cant / (  # cant [mm]
        2.0 * veh.contact_half_spacing)
    assert q.acceleration(o)[0, 0] == pytest.approx(expected, rel=1e-9)
    assert expected > 0.4  # 70 km/h is above the 55 km/h the cant balances


def test_body_sensor_stations_are_the_solvers_bogie_stations():
    env = gym.make(ID, task="curve", n_cars=2)
    sim = env.unwrapped.batch
    veh = env.unwrapped.config.scenario.vehicle
    expected = np.asarray(sim.car_offsets)[:, None] + veh.bogie_offsets()[None, :]
    np.testing.assert_allclose(body_sensor_offsets(veh, 2), expected, atol=1e-12)


def test_straight_track_skyhook_is_unchanged_and_has_no_curve():
    env = gym.make(ID, task="service", speed_kmh=70.0)
    ctrl = Skyhook.for_env(env, c_vertical=30e3, c_lateral=20e3)
    plain = Skyhook.for_env(env, curve_aware=False, c_vertical=30e3, c_lateral=20e3)
    assert "curve" not in ctrl.params and ctrl.estimator.curve is None
    rows = _passage(env, ctrl)[:300]
    state = None
    for obs, _, action, _ in rows:
        a, state = plain.predict(obs, state)
        assert np.array_equal(a, action)


def test_curve_aware_estimate_drops_the_quasi_static_velocity_the_plain_one_integrates():
    """In the steady curve at 70 km/h the plain estimator's lateral velocity is the DC gain
    of its leaky integrator times a_nc, dt a_nc / (1 - alpha) (about 0.4 m/s, a drift no
    car body has); the curve-aware one stays at the body's own motion (< 10 % of it)."""
    env = gym.make(ID, task="curve", speed_kmh=70.0, acc_noise_density=0.0,
                   rate_noise_density=0.0, displacement_noise_density=0.0)
    gains = {"c_vertical": 0.0, "c_lateral": 0.0}  # passive actions: only the estimates
    aware = Skyhook.for_env(env, **gains)
    plain = Skyhook.for_env(env, curve_aware=False, **gains)
    assert "curve" in aware.params
    rows = _passage(env, aware)
    q = aware.estimator.curve
    est = plain.estimator
    dc = est.dt / (1.0 - est.alpha)
    s_plain = np.zeros((1, est.width))
    steady_plain, steady_aware, a_nc = [], [], []
    for obs, _, _, s_aware in rows:
        s_plain = est.update(obs[None].astype(float), s_plain)
        anc = q.acceleration(obs[None].astype(float))[0, 0]
        a_nc.append(anc)
        steady_plain.append(s_plain[0, 2])
        steady_aware.append(s_aware[2])
    a_nc = np.array(a_nc)
    # steady: well inside the circular curve, past the integrator's settling (5 time
    # constants of 1 / (2 pi 0.2 Hz))
    inside = np.flatnonzero(np.abs(a_nc - a_nc.max()) < 1e-9)
    settled = inside[inside > inside[0] + int(5 * 0.8 / est.dt)]
    assert settled.size > 50
    v_plain = np.mean(np.array(steady_plain)[settled])
    v_aware = np.mean(np.array(steady_aware)[settled])
    # the body reads a little more than a_nc: its own roll on the suspension (g phi_b)
    assert v_plain == pytest.approx(dc * a_nc.max(), rel=0.08)
    assert abs(v_aware) < 0.1 * abs(v_plain)


def test_curve_aware_skyhook_rebuilds_from_its_params():
    env = gym.make(ID, task="curve", speed_kmh=55.0)
    ctrl = Skyhook.for_env(env, c_vertical=30e3, c_lateral=20e3)
    again = Skyhook(**ctrl.params)
    state_a = state_b = None
    for obs, _, _, _ in _passage(env, ctrl)[:400]:
        a, state_a = ctrl.predict(obs, state_a)
        b, state_b = again.predict(obs, state_b)
        assert np.array_equal(a, b)


def test_quasi_static_model_refuses_bad_input():
    with pytest.raises(ValueError, match="strictly increasing"):
        QuasiStaticLateral([0.0, 0.0], [0.0, 0.0], [0.0, 0.0], 9.81, 0.75, [0.0], 0, 1, 90.0)
    with pytest.raises(ValueError, match="contact_half_spacing"):
        QuasiStaticLateral([0.0, 1.0], [0.0, 0.0], [0.0, 0.0], 9.81, 0.0, [0.0], 0, 1, 90.0)
    with pytest.raises(ValueError, match="position_scale"):
        QuasiStaticLateral([0.0, 1.0], [0.0, 0.0], [0.0, 0.0], 9.81, 0.75, [0.0], 0, 1, 0.0)
    env = gym.make(ID, task="curve")
    cfg, labels = env.unwrapped.config, env.unwrapped.observation_labels
    with pytest.raises(ValueError, match="'speed'"):
        QuasiStaticLateral.for_env(cfg, [lab for lab in labels if lab != "speed"], [0.0])


def test_lqg_quasi_static_state_is_the_simulated_steady_curve():
    """The LQG's quasi-static state of the curve (the linear car's static deflection under
    the bodies' pseudo-forces -m a_nc, ``agents.lqr._LinearController._curve_model``)
    predicts what the simulator's car (the model's: AW2, nominal suspension) reads on the
    steady arc at 70 km/h (a_nc = 0.48 m/s^2, no sensor noise): the lateral strokes (about 15 mm) and the car-body lateral
    accelerations (a_nc itself) within 10 %, so the filter and the gain see only the
    deviation from it; on straight track it has none."""
    from agents.lqr import LQG

    assert LQG.for_env(gym.make(ID, task="service")).curve is None
    # the car the model is built for: AW2, the nominal suspension
    env = gym.make(ID, task="curve", speed_kmh=70.0, acc_noise_density=0.0,
                   rate_noise_density=0.0, displacement_noise_density=0.0,
                   payload_range=(1.0, 1.0), stiffness_tolerance=0.0, damping_tolerance=0.0)
    ctrl = LQG.for_env(env)
    labels = env.unwrapped.observation_labels
    picked = [i for i, j in enumerate(ctrl.index[0])
              if labels[j].startswith(("car 0 stroke 2", "car 0 stroke 5",
                                       "car 0 body lateral acc"))]
    assert len(picked) == 4
    rows = _passage(env, ctrl)
    a_nc = np.array([ctrl.curve.acceleration(o[None].astype(float))[0, 0] for o, *_ in rows])
    steady = np.flatnonzero(np.abs(a_nc - a_nc.max()) < 1e-9)
    steady = steady[steady > steady[0] + 150]  # the body settled on the arc
    assert steady.size > 50
    obs = np.array([rows[k][0] for k in steady]).astype(float)
    y = obs[:, ctrl.index[0]][:, picked]
    a = ctrl.curve.acceleration(obs)[:, :3]
    predicted = (a @ ctrl.curve_rows.T)[:, picked]
    np.testing.assert_allclose(predicted.mean(axis=0), y.mean(axis=0), rtol=0.10)
    assert np.abs(y.mean(axis=0)).min() > 0.4  # every entry well off zero (obs units)
