"""LQR and LQG: the linear model against the simulator's step, the zero-order-hold cost
against quadrature, closed-loop and observer stability, and whole passages."""

import gymnasium as gym
import numpy as np
import pytest
from scipy.integrate import quad_vec
from scipy.linalg import expm

import limenv  # noqa: F401
from agents.controllers import Passive, classical_for
from agents.linear_model import N_DOF, BridgeInterface, CarLinearModel, zoh_cost
from agents.lqr import LQG, LQR, NoiseModel
from agents.rollout import passage

# a perfect track and the train on the run-in: the car starts at its static equilibrium and
# every motion comes from the actions (rigid contact: the model's own)
STILL = {"n_cars": 1, "n_modes": 4, "irregularity": "none", "speed_kmh": 70.0,
         "contact": "rigid", "run_in": 60.0}
SHORT = {"n_cars": 1, "n_modes": 4, "run_in": 5.0, "run_out": 1.0, "speed_kmh": 90.0}


def _state_reader(model, labels):
    """Physical car state from the full observation: least squares over its rows."""
    rows = [model.observation_row(label, 0) for label in labels]
    use = [i for i, r in enumerate(rows) if r is not None and np.any(r[0])]
    return use, np.linalg.pinv(np.array([rows[i][0] for i in use]))


@pytest.mark.parametrize("control", ["suspension", "both"])
def test_linear_model_matches_finite_differences_of_the_step(control):
    """A small pulse of each action, then zero actions: once the input stops changing, the
    state follows the model's one-step map ``x' = A x`` and the pulse's response
    ``A^(k-1) B a`` (in a step where an unlagged input jumps, the simulator's Newmark
    steps delay it by about half a physics step: a phase lag of 3 % of the response of
    the 10 Hz bogie modes), and every sensor entry follows its output row."""
    full = gym.make("LimBridge-v0", control=control, observation="full", **STILL)
    sensors = gym.make("LimBridge-v0", control=control, **STILL)
    model = CarLinearModel.for_config(full.unwrapped.config)
    d = model.discretize()
    use, reader = _state_reader(model, full.unwrapped.observation_labels)
    labels = sensors.unwrapped.observation_labels
    srows = [(i, model.observation_row(label, 0)) for i, label in enumerate(labels)]
    srows = [(i, r) for i, r in srows if r is not None]
    assert len(srows) == len(labels) - 2  # all but speed and position
    blocks = {"u": slice(0, N_DOF), "u'": slice(N_DOF, 2 * N_DOF),
              "f_act": slice(2 * N_DOF, model.nx)}
    for j in range(model.nu):
        obs, _ = full.reset(seed=0)
        sensors.reset(seed=0)
        assert np.all(obs[use] @ reader.T == 0.0)  # the static equilibrium
        pulse = np.zeros(model.nu, dtype=np.float32)
        pulse[j] = 0.05  # small: the LIM force stays in its linear range
        response = d.B @ pulse.astype(np.float64)
        x = None
        for k in range(6):
            a = pulse if k == 0 else 0.0 * pulse
            obs, *_ = full.step(a)
            sobs, *_ = sensors.step(a)
            x_next = obs[use] @ reader.T
            if k >= 1:
                response = d.A @ response
            if k >= 2:
                for name, sl in blocks.items():
                    scale = np.abs(x_next[sl]).max()
                    if scale == 0.0:  # a lagged force after a motor pulse stays 0
                        continue
                    assert np.abs(x_next[sl] - d.A[sl] @ x).max() < 0.01 * scale, (j, k, name)
                    assert np.abs(x_next[sl] - response[sl]).max() < 0.05 * scale, (j, k, name)
            y = np.array([r[0] @ x_next + r[1] @ a for _, r in srows])
            measured = sobs[[i for i, _ in srows]]
            assert np.abs(y - measured).max() < 0.01 * np.abs(measured).max(), (j, k)
            x = x_next


def test_zero_order_hold_cost_is_the_mean_of_the_continuous_cost_over_the_step():
    rng = np.random.default_rng(3)
    n, m, dt = 4, 2, 0.05
    A = rng.normal(size=(n, n)) - 2.0 * np.eye(n)
    B = rng.normal(size=(n, m))
    G = rng.normal(size=(n + m, n + m))
    W = G @ G.T
    Ad, Bd, Wd = zoh_cost(A, B, W, dt)
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = A, B

    def integrand(s):
        phi = expm(big * s)
        return phi.T @ W @ phi

    twin, _ = quad_vec(integrand, 0.0, dt)
    np.testing.assert_allclose(Wd, twin / dt, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Ad, expm(A * dt), rtol=1e-12)
    np.testing.assert_allclose(Bd, expm(big * dt)[:n, n:], rtol=1e-10)


@pytest.mark.parametrize("control", ["suspension", "motor", "both"])
def test_closed_loop_and_observer_are_stable(control):
    env = gym.make("LimBridge-v0", control=control, observation="full", **SHORT)
    lqr, lqg = LQR.for_env(env), LQG.for_env(env)
    for ctrl in (lqr, lqg):
        assert np.abs(ctrl.closed_loop_eigenvalues()).max() < 1.0
        assert np.abs(ctrl.observer_eigenvalues()).max() < 1.0
    # the open loop is stable too (passive dampers); the gain damps its slowest mode more
    open_loop = np.abs(np.linalg.eigvals(lqr.disc.A)).max()
    if control != "motor":
        assert np.abs(lqr.closed_loop_eigenvalues()).max() < open_loop


def test_lqr_needs_the_full_observation_and_noise_levels_are_checked():
    env = gym.make("LimBridge-v0", **SHORT)
    with pytest.raises(ValueError, match="observation='full'"):
        LQR.for_env(env)
    with pytest.raises(ValueError, match="NoiseModel.gyro"):
        NoiseModel(gyro=0.0)
    assert "lqg" in classical_for(env) and "lqr" not in classical_for(env)


@pytest.mark.parametrize("contact", ["rigid", "hertz", "creep"])
def test_lqr_and_lqg_lower_carbody_acceleration_against_passive(contact):
    full = gym.make("LimBridge-v0", observation="full", contact=contact, **SHORT)
    sensors = gym.make("LimBridge-v0", contact=contact, **SHORT)
    passive = passage(sensors, Passive.for_env(sensors), 7)
    for env, ctrl in ((full, LQR.for_env(full)), (sensors, LQG.for_env(sensors))):
        row = passage(env, ctrl, 7)
        assert not row["terminated"] and row["steps"] == env.unwrapped.episode_steps
        assert row["carbody_vertical_rms_cms2"] < 0.8 * passive["carbody_vertical_rms_cms2"]
        assert row["return"] > passive["return"]


def test_predict_keeps_each_rows_filter_state():
    env = gym.make("LimBridge-v0", n_cars=2, **{k: v for k, v in SHORT.items() if k != "n_cars"})
    ctrl = LQG.for_env(env)
    obs = np.random.default_rng(0).normal(scale=0.1, size=(3,) + env.observation_space.shape)
    batch, state = ctrl.predict(obs, None, np.ones(3, dtype=bool))
    assert batch.shape == (3,) + env.action_space.shape and state.shape == (3, ctrl.state_width)
    single, _ = ctrl.predict(obs[2], None, True)
    np.testing.assert_allclose(single, batch[2], rtol=1e-6)
    # the cars share the gain: car 1's entries alone move car 1's actions alone
    labels = env.unwrapped.observation_labels
    only1 = np.zeros_like(obs)
    only1[:, [i for i, lab in enumerate(labels) if lab.startswith("car 1 ")]] = 0.1
    a, _ = ctrl.predict(only1, None, np.ones(3, dtype=bool))
    assert np.all(a[:, :6] == 0.0) and np.any(a[:, 6:] != 0.0)


# the car crossing the bridge on a perfect track: its motion beyond the car's own dynamics
# is the bridge's, which the full observation holds as modal coordinates
ON_BRIDGE = {"n_cars": 1, "n_modes": 4, "irregularity": "none", "speed_kmh": 70.0,
             "contact": "rigid", "run_in": 5.0}


def test_bridge_modes_explain_the_one_step_map_on_the_bridge():
    """Zero actions over the bridge: the car state after a step departs from the car's own
    map ``A x`` by the bridge's input ``E w_b + E_c w_b'`` (the interface motion from the
    observed modal coordinates through the mode shapes at the car's position, the mean of
    the step's two ends) to within a few per cent."""
    env = gym.make("LimBridge-v0", observation="full", **ON_BRIDGE)
    model = CarLinearModel.for_config(env.unwrapped.config)
    d, Ec = model.discretize(), model.discrete_rate_input()
    bridge = BridgeInterface.for_env(env)
    use, reader = _state_reader(model, env.unwrapped.observation_labels)
    obs, _ = env.reset(seed=0)
    rows, done = [obs], False
    while not done:
        obs, _, term, trunc, _ = env.step(np.zeros(env.action_space.shape, dtype=np.float32))
        rows.append(obs)
        done = term or trunc
    rows = np.array(rows, dtype=np.float64)
    x = rows[:, use] @ reader.T
    w, wd = bridge.motion(rows, 0)
    assert np.abs(w).max() > 5e-4  # the deck deflects by about a millimetre under the car
    car = slice(0, 2 * N_DOF)
    errors = []
    for k in np.flatnonzero(np.abs(w).max(axis=1) > 0.0)[:-1]:
        departure = x[k + 1] - d.A @ x[k]
        bridge_input = d.E @ (0.5 * (w[k] + w[k + 1])) + Ec @ (0.5 * (wd[k] + wd[k + 1]))
        errors.append(np.abs(departure - bridge_input)[car].max() / np.abs(departure[car]).max())
    assert len(errors) > 300 and np.median(errors) < 0.02


def test_bridge_feedforward_keeps_the_feedback_gain():
    """The track states are uncontrollable: the gain of the model with the track velocity
    has the LQR's own columns on the car state and the track, the closed loop stays
    stable, and the bridge's modal coordinates enter through the mode shapes at the car's
    position (none off the bridge)."""
    env = gym.make("LimBridge-v0", observation="full", **ON_BRIDGE)
    lqr = LQR.for_env(env)
    assert lqr.bridge is not None and LQR.for_env(env, bridge=False).bridge is None
    scale = np.abs(lqr.K).max()
    np.testing.assert_allclose(lqr.K_rate_model[:, :lqr.nz], lqr.K, rtol=0, atol=1e-5 * scale)
    assert np.abs(lqr.closed_loop_eigenvalues()).max() < 1.0
    assert np.abs(lqr.K_rate).max() > 0.0
    G, dG = lqr.bridge.shapes(-50.0, 0)  # the car before the bridge
    assert not G.any() and not dG.any()
    G, _ = lqr.bridge.shapes(0.5 * lqr.bridge.length, 0)
    assert np.abs(G).max() > 0.0


def test_lqr_with_the_bridge_modes_beats_the_lqr_without_them_on_the_bridge():
    env = gym.make("LimBridge-v0", observation="full", **ON_BRIDGE)
    passive = passage(env, Passive.for_env(env), 3)
    plain = passage(env, LQR.for_env(env, bridge=False), 3)
    bridge = passage(env, LQR.for_env(env), 3)
    assert bridge["return"] > plain["return"] > passive["return"]
    assert bridge["carbody_vertical_rms_cms2"] < plain["carbody_vertical_rms_cms2"]
